// The bundled scenes: every file loads and resolves, inserts what it says, and the named scenes
// keep the numbers the benchmarks and the docs quote.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "powderdem/collision.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"

namespace powderdem::scene {
namespace {

class BundledScenes : public testing::Test {
 protected:
  void SetUp() override { unsetenv("POWDERDEM_SCENE_DIR"); }

  static ResolvedScene resolve(const std::string& name) {
    return resolve_scene(load_scene_file(find_bundled_scene(name)));
  }
};

TEST_F(BundledScenes, EveryFileResolvesAndInsertsWhatItAsks) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(bundled_scene_dir())) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  EXPECT_GE(files.size(), 4u);
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const v1::Scene scene = load_scene_file(file);
    EXPECT_EQ(scene.name(), file.stem().string());
    EXPECT_FALSE(scene.description().empty());
    const ResolvedScene resolved = resolve_scene(scene);
    const Simulation simulation(resolved.config);
    for (const auto& entry : simulation.insertion_report().entries) {
      EXPECT_TRUE(entry.outcome.rfind("target volume reached", 0) == 0 ||
                  entry.outcome == "reached max_count")
          << entry.kind << ": " << entry.outcome;
    }
  }
}

TEST_F(BundledScenes, SettleIsAFewThousandPa12Spheres) {
  const ResolvedScene r = resolve("settle");
  const SimulationConfig& c = r.config;
  const Simulation simulation(c);
  EXPECT_NEAR(static_cast<double>(simulation.bodies().size()), 3000.0, 300.0);
  const Material& m = c.materials[0];
  EXPECT_DOUBLE_EQ(m.youngs_modulus_pa, 2.3e6);
  EXPECT_DOUBLE_EQ(m.surface_energy_j_per_m2, 1e-5);
  EXPECT_NEAR(restitution_coefficient(m.normal_dissipation_s,
                                      {0.5 * 1000.0 * std::pow(29.6e-6, 3) * std::numbers::pi / 6.0,
                                       29.6e-6 / 4.0, 2.3e6 / (2.0 * (1.0 - 0.16))},
                                      0.05),
              0.7, 1e-6);
  EXPECT_EQ(c.models.adhesion, AdhesionModel::kJkr);
  EXPECT_DOUBLE_EQ(c.populations[0].temperature_k, 393.0);
  EXPECT_DOUBLE_EQ(c.planes[0].temperature_k, 443.0);
  EXPECT_TRUE(c.domain.periodic_y);
  EXPECT_DOUBLE_EQ(c.domain.upper_m.x() - c.domain.lower_m.x(), 0.75e-3);
  EXPECT_DOUBLE_EQ(c.domain.upper_m.y() - c.domain.lower_m.y(), 0.75e-3);
  EXPECT_NEAR(c.end_time_s, 0.02, 0.005);
}

TEST_F(BundledScenes, SpreadSpheresCrossesTheBed) {
  const SimulationConfig c = resolve("spread-spheres").config;
  ASSERT_TRUE(c.blade.has_value());
  EXPECT_DOUBLE_EQ(c.blade->gap_m, 100e-6);
  EXPECT_DOUBLE_EQ(c.blade->speed_m_per_s, 0.05);
  EXPECT_DOUBLE_EQ(c.domain.removal_x_m, c.blade->stop_x_m);
  EXPECT_GE(c.blade->start_time_s, 0.005);
  EXPECT_GE(c.end_time_s, c.blade->start_time_s +
                              (c.blade->stop_x_m - c.blade->start_x_m) / c.blade->speed_m_per_s);
  const Simulation simulation(c);
  EXPECT_GE(simulation.bodies().size(), 2000);
  EXPECT_LE(simulation.bodies().size(), 6000);
  for (Eigen::Index i = 0; i < simulation.bodies().size(); ++i) {
    ASSERT_GT(simulation.bodies().position_m(0, i), c.blade->start_x_m)
        << "inserted in front of the blade";
  }
}

// The benchmark scenes: the numbers of the benchmark definition, exactly.
void expect_benchmark(const SimulationConfig& c, std::int64_t count, double footprint_m) {
  const double d = 30e-6;
  ASSERT_EQ(c.populations.size(), 1u);
  EXPECT_EQ(c.populations[0].diameter_min_m, d);
  EXPECT_EQ(c.populations[0].diameter_max_m, d);
  const Material& m = c.materials[c.populations[0].material];
  EXPECT_EQ(m.density_kg_per_m3, 1000.0);
  EXPECT_EQ(m.youngs_modulus_pa, 10e6);
  EXPECT_EQ(m.poisson_ratio, 0.3);
  EXPECT_EQ(m.friction_coefficient, 0.5);
  EXPECT_EQ(m.surface_energy_j_per_m2, 0.0);
  const CollisionPartners pair{0.5 * 1000.0 * d * d * d * std::numbers::pi / 6.0, d / 4.0,
                               10e6 / (2.0 * (1.0 - 0.09))};
  EXPECT_NEAR(restitution_coefficient(m.normal_dissipation_s, pair, 0.01), 0.5, 1e-6);
  EXPECT_EQ(c.models.tangential, TangentialModel::kMindlin);
  EXPECT_EQ(c.models.adhesion, AdhesionModel::kNone);
  EXPECT_FALSE(c.models.thermal_softening);
  EXPECT_EQ(c.domain.upper_m.x() - c.domain.lower_m.x(), footprint_m);
  EXPECT_EQ(c.domain.upper_m.y() - c.domain.lower_m.y(), footprint_m);
  EXPECT_TRUE(c.domain.periodic_y);
  EXPECT_FALSE(c.domain.periodic_x);
  ASSERT_EQ(c.planes.size(), 3u);
  EXPECT_EQ(c.planes[0].point_m.z(), 0.0);
  EXPECT_EQ(c.planes[1].point_m.x(), 0.0);
  EXPECT_EQ(c.planes[1].normal, Vector3::UnitX());
  EXPECT_EQ(c.planes[2].point_m.x(), footprint_m);
  EXPECT_EQ(c.planes[2].normal, -Vector3::UnitX());
  EXPECT_EQ(c.gravity_m_per_s2, Vector3(0.0, 0.0, -9.81));
  ASSERT_EQ(c.insertions.size(), 1u);
  const auto& lattice = std::get<LatticeInsertion>(c.insertions[0]);
  EXPECT_DOUBLE_EQ(lattice.spacing_m, 1.1 * d);
  EXPECT_DOUBLE_EQ(lattice.jitter_m, 0.03 * d);
  EXPECT_EQ(lattice.velocity_amplitude_m_per_s, 0.01);
  EXPECT_EQ(lattice.max_count, count);
  std::int64_t sites = 1;
  for (int a = 0; a < 3; ++a) {
    sites *= static_cast<std::int64_t>(
        std::floor((lattice.region.upper_m[a] - lattice.region.lower_m[a]) / lattice.spacing_m));
  }
  EXPECT_GE(sites, count);
  EXPECT_EQ(c.time_step.fixed_dt_s, 1e-7);
  EXPECT_EQ(std::llround(c.end_time_s / c.time_step.fixed_dt_s), 100'000);
  const Simulation simulation(c);
  EXPECT_EQ(simulation.bodies().size(), count);
}

TEST_F(BundledScenes, BenchSettle5k) {
  expect_benchmark(resolve("bench-settle-5k").config, 5000, 0.75e-3);
}

TEST_F(BundledScenes, BenchSettle20k) {
  expect_benchmark(resolve("bench-settle-20k").config, 20000, 1.5e-3);
}

TEST_F(BundledScenes, FindsByNameOnly) {
  EXPECT_EQ(find_bundled_scene("settle"), bundled_scene_dir() / "settle.json");
  for (const char* bad : {"../settle", "a/b", "..", "", "nope"}) {
    try {
      find_bundled_scene(bad);
      ADD_FAILURE() << "found " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field_path(), "scene");
    }
  }
  try {
    find_bundled_scene("nope");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("available: "), std::string::npos) << what;
    EXPECT_NE(what.find("settle"), std::string::npos) << what;
  }
}

TEST_F(BundledScenes, EnvironmentOverridesTheDirectory) {
  const auto dir = std::filesystem::temp_directory_path() / "powderdem_bundled_scene_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "only.json") << "{}";
  setenv("POWDERDEM_SCENE_DIR", dir.c_str(), 1);
  EXPECT_EQ(bundled_scene_dir(), dir);
  EXPECT_EQ(find_bundled_scene("only"), dir / "only.json");
  EXPECT_THROW(find_bundled_scene("settle"), ConfigError);
  unsetenv("POWDERDEM_SCENE_DIR");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace powderdem::scene
