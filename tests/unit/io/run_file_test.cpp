#include "powderdem/io/run_file.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <numeric>
#include <sstream>
#include <tuple>

#include "io_test_support.hpp"
#include "powderdem/analysis/temperature_field.hpp"

namespace powderdem::io {
namespace {

using testing::exists;
using testing::read;
using testing::scalar_attribute;
using testing::shape;
using testing::string_attribute;

const std::string kScene =
    R"({"name": "three spheres", "note": "quotes \" and <xml> & unicode µm"})";

// What a snapshot must hold, kept from the Simulation at the time it was written.
struct Expected {
  double time_s;
  std::int64_t step;
  BodyArrays bodies;
  std::vector<double> radius_m;
};

Expected expect(const Simulation& sim) {
  std::vector<double> radius(sim.spheres().radius_m.data(),
                             sim.spheres().radius_m.data() + sim.spheres().radius_m.size());
  return {sim.time_s(), sim.step_index(), sim.bodies(), radius};
}

template <class T>
bool same_bits(const std::vector<T>& stored, const T* expected, std::size_t count) {
  return stored.size() == count && testing::same_bits(stored.data(), expected, count);
}

void check_snapshot(hid_t file, int index, const Expected& e) {
  char name[32];
  std::snprintf(name, sizeof name, "/snapshots/%06d", index);
  const std::string group = name;
  auto in_group = [&](const char* leaf) { return group + "/" + leaf; };
  SCOPED_TRACE(group);
  ASSERT_TRUE(exists(file, group));
  EXPECT_EQ(scalar_attribute<double>(file, group, "time"), e.time_s);
  EXPECT_EQ(scalar_attribute<std::int64_t>(file, group, "step"), e.step);
  EXPECT_EQ(string_attribute(file, group, "phase"), "settling");

  const auto n = static_cast<std::size_t>(e.bodies.size());
  for (const char* vector : {"position", "velocity", "angular_velocity"}) {
    EXPECT_EQ(shape(file, in_group(vector)), (std::vector<hsize_t>{n, 3})) << vector;
  }
  for (const char* scalar : {"radius", "temperature", "population", "id", "shape"}) {
    EXPECT_EQ(shape(file, in_group(scalar)), (std::vector<hsize_t>{n})) << scalar;
  }
  EXPECT_EQ(shape(file, in_group("orientation")), (std::vector<hsize_t>{n, 4}));
  EXPECT_TRUE(
      same_bits(read<double>(file, in_group("orientation")), e.bodies.orientation.data(), 4 * n));
  EXPECT_TRUE(same_bits(read<std::int32_t>(file, in_group("shape")), e.bodies.shape.data(), n));
  // Row i of position is body i's (x, y, z), exactly.
  const auto position = read<double>(file, in_group("position"));
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(position[3 * i + k], e.bodies.position_m(k, Eigen::Index(i)));
    }
  }
  EXPECT_TRUE(
      same_bits(read<double>(file, in_group("velocity")), e.bodies.velocity_m_per_s.data(), 3 * n));
  EXPECT_TRUE(same_bits(read<double>(file, in_group("angular_velocity")),
                        e.bodies.angular_velocity_rad_per_s.data(), 3 * n));
  EXPECT_TRUE(same_bits(read<double>(file, in_group("radius")), e.radius_m.data(), n));
  EXPECT_TRUE(
      same_bits(read<double>(file, in_group("temperature")), e.bodies.temperature_k.data(), n));
  EXPECT_TRUE(
      same_bits(read<std::int32_t>(file, in_group("population")), e.bodies.population.data(), n));
  EXPECT_TRUE(same_bits(read<std::int64_t>(file, in_group("id")), e.bodies.id.data(), n));

  const std::pair<const char*, const char*> units[] = {
      {"position", "m"}, {"velocity", "m/s"},  {"angular_velocity", "rad/s"},
      {"radius", "m"},   {"temperature", "K"}, {"population", "1"},
      {"id", "1"}};
  for (const auto& [dataset, unit] : units) {
    EXPECT_EQ(string_attribute(file, in_group(dataset), "unit"), unit) << dataset;
  }
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct XdmfSummary {
  std::vector<double> times_s;
  std::vector<std::string> references;  // "file.h5:/snapshots/000000/position", ...
};

// The text between `open` and the next `close`, after each occurrence of `marker`.
std::vector<std::string> fields(const std::string& xml, std::string_view marker,
                                std::string_view open, std::string_view close) {
  std::vector<std::string> found;
  for (std::size_t at = xml.find(marker); at != std::string::npos; at = xml.find(marker, at + 1)) {
    const std::size_t begin = xml.find(open, at) + open.size();
    found.push_back(xml.substr(begin, xml.find(close, begin) - begin));
  }
  return found;
}

XdmfSummary summarize_xdmf(const std::string& xml) {
  XdmfSummary summary;
  for (const std::string& time : fields(xml, "<Time ", "Value=\"", "\"")) {
    summary.times_s.push_back(std::stod(time));
  }
  summary.references = fields(xml, "<DataItem ", ">", "</DataItem>");
  return summary;
}

// Three snapshots, three series rows and an event, each checked against the Simulation.
TEST(RunFile, WritesSnapshotsSeriesAndEventsThatReadBack) {
  testing::ScratchDir dir;
  const auto path = dir / "run.h5";
  Simulation sim(testing::resting_spheres());
  std::vector<Expected> expected;
  std::vector<Diagnostics> rows;
  {
    RunFile run(path, kScene);
    EXPECT_EQ(run.path(), path);
    for (int k = 0; k < 3; ++k) {
      run.write_snapshot(sim);
      run.append_series(sim.diagnostics());
      expected.push_back(expect(sim));
      rows.push_back(sim.diagnostics());
      sim.step(40);
    }
    run.record_event(sim.time_s(), "parameters", "blade.speed_m_per_s: 0.05 -> 0.1");
    EXPECT_EQ(run.snapshot_count(), 3);
  }

  const testing::H5Object file = testing::open_read_only(path);
  EXPECT_EQ(string_attribute(file.get(), "/", "format"), "powderdem-run");
  EXPECT_EQ(scalar_attribute<std::int64_t>(file.get(), "/", "format_version"), 1);
  EXPECT_EQ(string_attribute(file.get(), "/", "scene"), kScene);
  for (int k = 0; k < 3; ++k) check_snapshot(file.get(), k, expected[k]);
  EXPECT_FALSE(exists(file.get(), "/snapshots/000003"));

  const std::pair<const char*, const char*> columns[] = {{"time", "s"},
                                                         {"step", "1"},
                                                         {"kinetic_energy", "J"},
                                                         {"contact_count", "1"},
                                                         {"max_overlap_ratio", "1"},
                                                         {"body_count", "1"},
                                                         {"removed_past_end", "1"},
                                                         {"removed_outside", "1"},
                                                         {"blade_front_x", "m"},
                                                         {"mean_temperature", "K"},
                                                         {"min_temperature", "K"},
                                                         {"max_temperature", "K"}};
  for (const auto& [column, unit] : columns) {
    const std::string dataset = std::string("/series/") + column;
    EXPECT_EQ(shape(file.get(), dataset), std::vector<hsize_t>{3}) << column;
    EXPECT_EQ(string_attribute(file.get(), dataset, "unit"), unit) << column;
  }
  const auto time = read<double>(file.get(), "/series/time");
  const auto energy = read<double>(file.get(), "/series/kinetic_energy");
  const auto contacts = read<std::int64_t>(file.get(), "/series/contact_count");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(time[k], rows[k].time_s);
    EXPECT_EQ(energy[k], rows[k].kinetic_energy_j);
    EXPECT_EQ(contacts[k], rows[k].contact_count);
  }
  EXPECT_GT(contacts[0], 0);
  // One load column per axis for each wall (the substrate here), in newtons.
  ASSERT_EQ(rows[0].wall_loads.size(), 1u);
  for (int axis = 0; axis < 3; ++axis) {
    const std::string dataset = std::string("/series/substrate_force_") + "xyz"[axis];
    EXPECT_EQ(string_attribute(file.get(), dataset, "unit"), "N");
    const auto load = read<double>(file.get(), dataset);
    ASSERT_EQ(load.size(), 3u);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(load[k], rows[k].wall_loads[0].force_n[axis]);
  }
  EXPECT_EQ(read<double>(file.get(), "/series/max_temperature"),
            (std::vector<double>{rows[0].max_temperature_k, rows[1].max_temperature_k,
                                 rows[2].max_temperature_k}));
  // Without heat transfer: no heat columns and no temperature field.
  for (const char* column : {"heat_content", "heat_balance_error", "mechanics_frozen",
                             "thermal_substeps", "substrate_heat_in", "substrate_heat_flow"}) {
    EXPECT_FALSE(exists(file.get(), std::string("/series/") + column)) << column;
  }
  EXPECT_FALSE(exists(file.get(), "/snapshots/000000/temperature_field"));

  EXPECT_EQ(read<double>(file.get(), "/events/time"), std::vector<double>{sim.time_s()});
  EXPECT_EQ(testing::read_strings(file.get(), "/events/kind"),
            std::vector<std::string>{"parameters"});
  EXPECT_EQ(testing::read_strings(file.get(), "/events/text"),
            std::vector<std::string>{"blade.speed_m_per_s: 0.05 -> 0.1"});
  EXPECT_EQ(string_attribute(file.get(), "/events/time", "unit"), "s");

  // The sidecar: one grid per snapshot at its time, every reference naming a dataset that exists.
  const auto xdmf_path = dir / "run.xdmf";
  ASSERT_TRUE(std::filesystem::exists(xdmf_path));
  EXPECT_FALSE(std::filesystem::exists(dir / "run.xdmf.tmp"));
  const std::string xml = slurp(xdmf_path);
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  const XdmfSummary summary = summarize_xdmf(xml);
  ASSERT_EQ(summary.times_s.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(summary.times_s[k], expected[k].time_s);
  // Connectivity, position and seven attributes; orientation (four components) is HDF5 only.
  EXPECT_EQ(summary.references.size(), 3u * 9u);
  EXPECT_EQ(xml.find("Name=\"spheres\""), std::string::npos);  // spheres only: no sphere grid
  for (const std::string& reference : summary.references) {
    const std::size_t colon = reference.find(':');
    ASSERT_NE(colon, std::string::npos) << reference;
    EXPECT_EQ(reference.substr(0, colon), "run.h5");
    EXPECT_TRUE(exists(file.get(), reference.substr(colon + 1))) << reference;
  }
}

// With heat transfer the series gain the heat books and each wall's heat, and every snapshot the
// binned x-z temperature field on the default grid over the domain.
TEST(RunFile, HeatTransferAddsHeatColumnsAndATemperatureField) {
  testing::ScratchDir dir;
  SimulationConfig config = testing::resting_spheres();
  config.heat = HeatTransfer{};
  config.planes.front().temperature_k = 443.0;  // warmer than the spheres: heat flows in
  Simulation sim(config);
  std::vector<Diagnostics> rows;
  std::vector<analysis::BinnedTemperature> fields;
  {
    RunFile run(dir / "run.h5", "{}");
    for (int k = 0; k < 2; ++k) {
      sim.step(40);
      run.write_snapshot(sim);
      run.append_series(sim.diagnostics());
      rows.push_back(sim.diagnostics());
      fields.push_back(
          analysis::bin_temperature(sim.bodies(), analysis::domain_temperature_grid(config.domain)));
    }
  }
  ASSERT_TRUE(rows[1].heat);
  EXPECT_GT(rows[1].wall_loads[0].heat_in_j, 0.0);
  // The substrate's heat flow is its wall column, substrate_heat_flow.
  EXPECT_EQ(rows[1].heat->substrate_heat_flow_w, rows[1].wall_loads[0].heat_flow_w);

  const testing::H5Object file = testing::open_read_only(dir / "run.h5");
  const std::tuple<const char*, const char*, std::function<double(const Diagnostics&)>> columns[] =
      {
          {"heat_content", "J", [](const Diagnostics& d) { return d.heat->heat_content_j; }},
          {"heat_from_walls", "J", [](const Diagnostics& d) { return d.heat->heat_from_walls_j; }},
          {"heat_from_ambient", "J",
           [](const Diagnostics& d) { return d.heat->heat_from_ambient_j; }},
          {"heat_removed", "J", [](const Diagnostics& d) { return d.heat->heat_removed_j; }},
          {"heat_balance_error", "J",
           [](const Diagnostics& d) { return d.heat->balance_error_j(); }},
          {"substrate_heat_in", "J",
           [](const Diagnostics& d) { return d.wall_loads[0].heat_in_j; }},
          {"substrate_heat_flow", "W",
           [](const Diagnostics& d) { return d.wall_loads[0].heat_flow_w; }},
      };
  for (const auto& [column, unit, value] : columns) {
    const std::string dataset = std::string("/series/") + column;
    EXPECT_EQ(string_attribute(file.get(), dataset, "unit"), unit) << column;
    EXPECT_EQ(read<double>(file.get(), dataset),
              (std::vector<double>{value(rows[0]), value(rows[1])}))
        << column;
  }
  for (const char* column : {"mechanics_frozen", "thermal_substeps"}) {
    const std::string dataset = std::string("/series/") + column;
    EXPECT_EQ(string_attribute(file.get(), dataset, "unit"), "1") << column;
    EXPECT_EQ(shape(file.get(), dataset), std::vector<hsize_t>{2}) << column;
  }
  EXPECT_EQ(read<std::int64_t>(file.get(), "/series/mechanics_frozen"),
            (std::vector<std::int64_t>{0, 0}));
  EXPECT_EQ(read<std::int64_t>(file.get(), "/series/thermal_substeps"),
            (std::vector<std::int64_t>{rows[0].heat->substeps, rows[1].heat->substeps}));
  EXPECT_EQ(string_attribute(file.get(), "/series/substrate_force_z", "unit"), "N");

  for (int k = 0; k < 2; ++k) {
    const std::string group = "/snapshots/00000" + std::to_string(k) + "/temperature_field";
    SCOPED_TRACE(group);
    EXPECT_EQ(shape(file.get(), group + "/mean_temperature"), (std::vector<hsize_t>{16, 64}));
    EXPECT_EQ(shape(file.get(), group + "/count"), (std::vector<hsize_t>{16, 64}));
    const auto mean = read<double>(file.get(), group + "/mean_temperature");
    EXPECT_TRUE(same_bits(mean, fields[k].mean_temperature_k.data(), 16 * 64));
    const auto count = read<std::int64_t>(file.get(), group + "/count");
    EXPECT_EQ(count, fields[k].count);
    EXPECT_EQ(std::accumulate(count.begin(), count.end(), std::int64_t{0}), rows[k].body_count);
    const auto x_edges = read<double>(file.get(), group + "/x_edges");
    const auto z_edges = read<double>(file.get(), group + "/z_edges");
    ASSERT_EQ(x_edges.size(), 65u);
    ASSERT_EQ(z_edges.size(), 17u);
    EXPECT_EQ(x_edges.front(), config.domain.lower_m.x());
    EXPECT_EQ(x_edges.back(), config.domain.upper_m.x());
    EXPECT_DOUBLE_EQ(x_edges[1] - x_edges[0], 300e-6 / 64);
    EXPECT_EQ(z_edges.front(), config.domain.lower_m.z());
    EXPECT_EQ(z_edges.back(), config.domain.upper_m.z());
    const std::pair<const char*, const char*> units[] = {
        {"mean_temperature", "K"}, {"count", "1"}, {"x_edges", "m"}, {"z_edges", "m"}};
    for (const auto& [dataset, unit] : units) {
      EXPECT_EQ(string_attribute(file.get(), group + "/" + dataset, "unit"), unit) << dataset;
    }
  }
}

// A clump is written as one body (equivalent radius, orientation, shape) and as the spheres it is
// made of, in a second grid of the sidecar.
TEST(RunFile, ClumpsAreWrittenAsBodiesAndAsTheirSpheres) {
  testing::ScratchDir dir;
  SimulationConfig config = testing::resting_spheres();
  Population clumps = testing::test_population();
  clumps.name = "clumps";
  clumps.shapes.push_back(make_clump_shape("pair", {Vector3(0, 0, -5e-6), Vector3(0, 0, 5e-6)},
                                           {7e-6, 7e-6}, 64, 2000));
  config.populations.push_back(clumps);
  ExplicitParticle clump = testing::particle({250e-6, 150e-6, 100e-6});
  clump.population = 1;
  clump.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Vector3::UnitX()));
  std::get<ExplicitInsertion>(config.insertions.front()).particles.push_back(clump);
  const Simulation sim(config);
  { RunFile(dir / "run.h5", "{}").write_snapshot(sim); }

  const testing::H5Object file = testing::open_read_only(dir / "run.h5");
  const std::string group = "/snapshots/000000";
  const auto shapes = read<std::int32_t>(file.get(), group + "/shape");
  EXPECT_EQ(shapes, (std::vector<std::int32_t>{-1, -1, -1, -1, 0}));
  const auto radius = read<double>(file.get(), group + "/radius");
  EXPECT_NEAR(radius[4], 15e-6, 1e-12);  // the equivalent radius
  const auto q = read<double>(file.get(), group + "/orientation");
  EXPECT_NEAR(q[4 * 4 + 1], std::sin(0.25), 1e-15);
  EXPECT_EQ(shape(file.get(), group + "/spheres/position"), (std::vector<hsize_t>{6, 3}));
  EXPECT_TRUE(same_bits(read<double>(file.get(), group + "/spheres/position"),
                        sim.spheres().position_m.data(), 18));
  const auto owner = read<std::int64_t>(file.get(), group + "/spheres/body_id");
  EXPECT_EQ(owner[4], owner[5]);
  EXPECT_EQ(owner[4], sim.bodies().id[4]);
  const std::string xml = slurp(dir / "run.xdmf");
  EXPECT_NE(xml.find("Name=\"spheres\""), std::string::npos);
  for (const std::string& reference : summarize_xdmf(xml).references) {
    EXPECT_TRUE(exists(file.get(), reference.substr(reference.find(':') + 1))) << reference;
  }
}

TEST(RunFile, SnapshotWithoutBodiesStaysOutOfTheSidecar) {
  testing::ScratchDir dir;
  SimulationConfig empty_scene = testing::resting_spheres();
  std::get<ExplicitInsertion>(empty_scene.insertions.front()).particles.clear();
  const Simulation empty(empty_scene);
  const Simulation full(testing::resting_spheres());
  {
    RunFile run(dir / "run.h5", "{}");
    run.write_snapshot(empty);
    run.write_snapshot(full);
  }
  const testing::H5Object file = testing::open_read_only(dir / "run.h5");
  EXPECT_EQ(shape(file.get(), "/snapshots/000000/position"), (std::vector<hsize_t>{0, 3}));
  EXPECT_EQ(shape(file.get(), "/snapshots/000000/id"), std::vector<hsize_t>{0});
  const XdmfSummary summary = summarize_xdmf(slurp(dir / "run.xdmf"));
  ASSERT_EQ(summary.times_s.size(), 1u);
  for (const std::string& reference : summary.references) {
    EXPECT_EQ(reference.find("/snapshots/000000/"), std::string::npos) << reference;
  }
}

TEST(RunFile, ReplacesAnEarlierRunAndItsSidecar) {
  testing::ScratchDir dir;
  const auto path = dir / "run.h5";
  Simulation sim(testing::resting_spheres());
  {
    RunFile first(path, "{}");
    first.write_snapshot(sim);
    first.write_snapshot(sim);
  }
  {
    RunFile second(path, R"({"second": true})");
    EXPECT_EQ(second.snapshot_count(), 0);
    // No snapshot yet: a sidecar left over would describe datasets that are gone.
    EXPECT_FALSE(std::filesystem::exists(dir / "run.xdmf"));
  }
  const testing::H5Object file = testing::open_read_only(path);
  EXPECT_FALSE(exists(file.get(), "/snapshots/000000"));
  EXPECT_EQ(string_attribute(file.get(), "/", "scene"), R"({"second": true})");
}

TEST(RunFile, SummaryHasTheLastRowPhaseAndFailure) {
  testing::ScratchDir dir;
  Simulation sim(testing::resting_spheres());
  {
    RunFile run(dir / "run.h5", R"({"name": "summary"})");
    run.record_event(0.0, "phase", "settling");
    run.append_series(sim.diagnostics());
    sim.step(3);
    run.append_series(sim.diagnostics());
    run.record_event(sim.time_s(), "phase", "spreading");
    run.record_event(sim.time_s(), "failure", "overlap guard");
  }
  const RunFileSummary summary = read_run_file_summary(dir / "run.h5");
  EXPECT_EQ(summary.scene_json, R"({"name": "summary"})");
  EXPECT_EQ(summary.step, 3);
  EXPECT_EQ(summary.time_s, sim.time_s());
  EXPECT_EQ(summary.body_count, sim.bodies().size());
  EXPECT_EQ(summary.phase, "spreading");
  EXPECT_EQ(summary.failure, "overlap guard");

  { RunFile empty(dir / "empty.h5", "{}"); }
  EXPECT_EQ(read_run_file_summary(dir / "empty.h5").step, 0);
  EXPECT_EQ(read_run_file_summary(dir / "empty.h5").failure, "");
  std::ofstream(dir / "other.h5") << "not hdf5";
  EXPECT_THROW(read_run_file_summary(dir / "other.h5"), std::runtime_error);
}

TEST(RunFile, StoresALargeSceneAttribute) {
  // Compact HDF5 attributes stop at 64 KiB; a scene listing many particles is larger.
  testing::ScratchDir dir;
  const std::string scene = "{\"blob\": \"" + std::string(300'000, 'x') + "\"}";
  { RunFile run(dir / "run.h5", scene); }
  const testing::H5Object file = testing::open_read_only(dir / "run.h5");
  EXPECT_EQ(string_attribute(file.get(), "/", "scene"), scene);
}

TEST(RunFile, UnwritableLocationThrowsNamingThePath) {
  const std::filesystem::path path = "/nonexistent-directory/run.h5";
  try {
    RunFile run(path, "{}");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

// Kills and reaps a forked child however the test ends, so a failed assertion leaves no process
// behind holding the test's output open.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  ~Child() {
    if (pid_ > 0) kill_and_wait();
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  int kill_and_wait() {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_;
};

// A writer killed with SIGKILL never closes its file. Everything written before its last flush
// must be readable by another process, both while the writer is alive and after it is gone.
TEST(RunFile, KilledWriterLeavesSnapshotsReadable) {
  testing::ScratchDir dir;
  const auto path = dir / "run.h5";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(ready[0]);
    char status = 'K';
    try {
      Simulation sim(testing::resting_spheres());
      RunFile run(path, kScene);
      for (int k = 0; k < 2; ++k) {
        run.write_snapshot(sim);
        run.append_series(sim.diagnostics());
        sim.step(40);
      }
      run.record_event(sim.time_s(), "failure", "about to be killed");
      [[maybe_unused]] const auto written = ::write(ready[1], &status, 1);
      for (;;) ::pause();
    } catch (...) {
      status = 'E';
      [[maybe_unused]] const auto written = ::write(ready[1], &status, 1);
    }
    ::_exit(1);
  }
  Child writer(pid);
  ::close(ready[1]);
  char status = 0;
  ASSERT_EQ(::read(ready[0], &status, 1), 1);
  ::close(ready[0]);

  // The same scene stepped the same way gives the states the child wrote.
  Simulation replay(testing::resting_spheres());
  std::vector<Expected> expected;
  for (int k = 0; k < 2; ++k) {
    expected.push_back(expect(replay));
    replay.step(40);
  }
  auto check_file = [&] {
    const testing::H5Object file = testing::open_read_only(path);
    for (int k = 0; k < 2; ++k) check_snapshot(file.get(), k, expected[k]);
    EXPECT_EQ(shape(file.get(), "/series/time"), std::vector<hsize_t>{2});
    EXPECT_EQ(testing::read_strings(file.get(), "/events/text"),
              std::vector<std::string>{"about to be killed"});
    EXPECT_EQ(scalar_attribute<std::int64_t>(file.get(), "/snapshots", "committed"), 2);
    EXPECT_EQ(scalar_attribute<std::int64_t>(file.get(), "/series", "committed"), 2);
    EXPECT_EQ(scalar_attribute<std::int64_t>(file.get(), "/events", "committed"), 1);
  };
  {
    SCOPED_TRACE("writer alive");
    ASSERT_EQ(status, 'K');
    check_file();
  }
  ASSERT_TRUE(WIFSIGNALED(writer.kill_and_wait()));
  {
    SCOPED_TRACE("writer killed");
    check_file();
    EXPECT_EQ(summarize_xdmf(slurp(dir / "run.xdmf")).times_s.size(), 2u);
  }
}

// The sidecar of a long run is written less often than its snapshots once it outgrows them, but
// it always names a prefix of the committed snapshots, and all of them once the file closes.
TEST(RunFile, ALongRunsSidecarLagsBehindItsSnapshotsButNeverAhead) {
  testing::ScratchDir dir;
  Simulation sim(testing::resting_spheres());
  constexpr int kSnapshots = 300;
  std::vector<std::size_t> named;
  {
    RunFile run(dir / "run.h5", "{}");
    for (int k = 0; k < kSnapshots; ++k) {
      run.write_snapshot(sim);
      named.push_back(summarize_xdmf(slurp(dir / "run.xdmf")).times_s.size());
      ASSERT_LE(named.back(), static_cast<std::size_t>(k + 1));
      if (k > 0) {
        ASSERT_GE(named.back(), named[named.size() - 2]);
      }
    }
    EXPECT_EQ(named.front(), 1u);
    EXPECT_LT(named.back(), static_cast<std::size_t>(kSnapshots)) << "never held back";
    // Held back by at most the snapshots whose data make a quarter of the sidecar's size.
    EXPECT_GT(named.back(), static_cast<std::size_t>(kSnapshots) / 2);
  }
  const XdmfSummary closed = summarize_xdmf(slurp(dir / "run.xdmf"));
  ASSERT_EQ(closed.times_s.size(), static_cast<std::size_t>(kSnapshots));
  for (const std::string& reference : closed.references) {
    EXPECT_EQ(reference.rfind("run.h5:/", 0), 0u) << reference;
  }
}

// An external reader (h5py, as ParaView or a notebook would) opens the file while it is written.
TEST(RunFile, PythonH5pyReadsAFileStillOpenForWriting) {
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  testing::ScratchDir dir;
  const auto path = dir / "run.h5";
  Simulation sim(testing::resting_spheres());
  RunFile run(path, kScene);
  for (int k = 0; k < 3; ++k) {
    run.write_snapshot(sim);
    run.append_series(sim.diagnostics());
    sim.step(20);
  }
  run.record_event(sim.time_s(), "phase", "run");
  const std::string command = "/usr/bin/python3 " POWDERDEM_IO_TEST_DIR "/check_run_file.py '" +
                              path.string() + "' 3 " + std::to_string(sim.bodies().size());
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << command;
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "h5py is not installed for /usr/bin/python3";
  EXPECT_EQ(WEXITSTATUS(status), 0) << command;
}

// A reader polls the file with h5py while a writer adds a snapshot and a series row every step:
// what it takes by the `committed` counts is always complete.
TEST(RunFile, LiveReaderSeesOnlyCompleteCommittedParts) {
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  testing::ScratchDir dir;
  const auto path = dir / "run.h5";
  { RunFile created(path, kScene); }  // the reader's first open finds a file
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      Simulation sim(testing::resting_spheres());
      RunFile run(path, kScene);
      for (;;) {
        run.write_snapshot(sim);
        run.append_series(sim.diagnostics());
        run.record_event(sim.time_s(), "phase", "run");
        sim.step(1);
      }
    } catch (...) {
    }
    ::_exit(1);
  }
  Child writer(pid);
  const std::string command =
      "/usr/bin/python3 " POWDERDEM_IO_TEST_DIR "/poll_run_file.py '" + path.string() + "' 2";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << command;
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "h5py is not installed for /usr/bin/python3";
  EXPECT_EQ(WEXITSTATUS(status), 0) << command;
}

}  // namespace
}  // namespace powderdem::io
