// The engine's results, bit for bit, against records of an earlier engine: bench-settle-5k after
// 20,000 steps and spread-spheres after its first 10 ms. Each body array and diagnostic is digested
// on its own (FNV-1a over its bytes), so a mismatch names what moved. The fields are listed here,
// not taken from the engine's field registry, so that adding a field does not change the record.
// The records were taken afresh once, when the cell list's traversal order became the axes by
// ascending cell count (z fastest in these scenes, where it had been x): every pair's place in the
// list and every sum's order changed with it. Until then the two mechanical records were those of
// the engine before issue 6's reshaping (bbe7b23), which it matched bit for bit.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"

namespace powderdem {
namespace {

using Record = std::map<std::string, std::string>;

std::string digest(const void* data, std::size_t bytes) {
  std::uint64_t hash = 14695981039346656037ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < bytes; ++k) hash = (hash ^ p[k]) * 1099511628211ull;
  std::ostringstream text;
  text << std::hex << std::setw(16) << std::setfill('0') << hash;
  return text.str();
}

template <class Values>
std::string digest_of(const Values& values) {
  return digest(values.data(), sizeof(*values.data()) * static_cast<std::size_t>(values.size()));
}

std::string hex_float(double value) {
  std::ostringstream text;
  text << std::hexfloat << value;
  return text.str();
}

Record record_of(const Simulation& sim) {
  const BodyArrays& b = sim.bodies();
  const Diagnostics d = sim.diagnostics();
  Record r;
  r["body_count"] = std::to_string(b.size());
  r["body.id"] = digest_of(b.id);
  r["body.position_m"] = digest_of(b.position_m);
  r["body.velocity_m_per_s"] = digest_of(b.velocity_m_per_s);
  r["body.angular_velocity_rad_per_s"] = digest_of(b.angular_velocity_rad_per_s);
  r["body.force_n"] = digest_of(b.force_n);
  r["body.torque_n_m"] = digest_of(b.torque_n_m);
  r["body.temperature_k"] = digest_of(b.temperature_k);
  r["time_s"] = hex_float(sim.time_s());
  r["step"] = std::to_string(sim.step_index());
  r["contact_count"] = std::to_string(d.contact_count);
  r["max_overlap_ratio"] = hex_float(d.max_overlap_ratio);
  r["kinetic_energy_j"] = hex_float(d.kinetic_energy_j);
  r["neighbor_rebuilds"] = std::to_string(d.neighbor_rebuilds);
  r["removed_past_end"] = std::to_string(d.removed_past_end);
  r["removed_outside"] = std::to_string(d.removed_outside);
  for (const WallLoad& load : d.wall_loads) {
    r["wall_load." + load.name] = hex_float(load.force_n.x()) + " " + hex_float(load.force_n.y()) +
                                  " " + hex_float(load.force_n.z());
  }
  if (d.heat) {
    r["heat.heat_content_j"] = hex_float(d.heat->heat_content_j);
    r["heat.heat_from_walls_j"] = hex_float(d.heat->heat_from_walls_j);
    r["heat.updates"] = std::to_string(d.heat->updates);
  }
  return r;
}

Record read_record(const std::string& path) {
  std::ifstream in(path);
  Record r;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.find(' ');
    r[line.substr(0, space)] = line.substr(space + 1);
  }
  return r;
}

void write_record(const std::string& path, const std::string& what, const Record& r) {
  std::ofstream out(path);
  out << "# " << what << ": digests (FNV-1a 64) and exact values of the final state.\n";
  for (const auto& [key, value] : r) out << key << ' ' << value << '\n';
}

// `record`: the record's name; `heat`: whether the scene keeps its heat transfer (the records of
// the reshaping predate heat transfer and hold the mechanics alone).
void check_scene(const std::string& scene_name, const std::string& record, bool heat,
                 const std::string& what, auto&& run) {
  v1::Scene description = scene::load_scene_file(scene::find_bundled_scene(scene_name));
  if (!heat) description.clear_heat();
  const auto resolved = scene::resolve_scene(description);
  Simulation sim(resolved.config);
  run(sim);
  const Record actual = record_of(sim);
  const std::string path = std::string(POWDERDEM_REFERENCE_DIR) + "/" + record + ".txt";
  if (std::getenv("POWDERDEM_REGENERATE") != nullptr) {
    write_record(path, what, actual);
    GTEST_SKIP() << "wrote " << path;
  }
  const Record expected = read_record(path);
  ASSERT_FALSE(expected.empty()) << "no record at " << path;
  for (const auto& [key, value] : expected) {
    const auto it = actual.find(key);
    EXPECT_TRUE(it != actual.end() && it->second == value)
        << key << ": recorded " << value << ", now "
        << (it == actual.end() ? "missing" : it->second);
  }
  EXPECT_EQ(actual.size(), expected.size()) << "the record lists different fields";
}

TEST(Regression, BenchSettle5kAfter20000Steps) {
  check_scene("bench-settle-5k", "bench-settle-5k", false, "bench-settle-5k after 20,000 steps",
              [](Simulation& sim) { sim.step(20'000); });
}

TEST(Regression, SpreadSpheresFirst10ms) {
  check_scene("spread-spheres", "spread-spheres", false,
              "spread-spheres (heat off) after its first 10 ms", [](Simulation& sim) {
                sim.step(static_cast<std::int64_t>(std::llround(0.010 / sim.dt_s())));
              });
}

// Heat transfer's own record (temperatures, heat books in the diagnostics it digests), taken when
// heat transfer landed (issue 8).
TEST(Regression, SpreadSpheresWithHeatFirst5ms) {
  check_scene("spread-spheres", "spread-spheres-heat", true,
              "spread-spheres with heat transfer after its first 5 ms", [](Simulation& sim) {
                ASSERT_TRUE(sim.config().heat);
                sim.step(static_cast<std::int64_t>(std::llround(0.005 / sim.dt_s())));
              });
}

}  // namespace
}  // namespace powderdem
