// resolve_scene: defaults (Table 1 of the PA12 paper), the A_n derivation, conversion and the
// validation of every value.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "powderdem/collision.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem_test/rejected_path.hpp"

namespace powderdem::scene {
namespace {

// The smallest scene resolve_scene accepts: everything else takes its default.
constexpr const char* minimal_scene = R"({
  "populations": [{"name": "spheres"}],
  "insertions": [{"random_box": {"region": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                                 "target_volume_m3": 1e-12}}],
  "end_time_s": 0.01
})";

// Uses every section, so that each validation rule has a field to break.
constexpr const char* full_scene = R"({
  "domain": {"box": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 1e-3}}},
  "materials": [{"name": "pa12"}],
  "substrate": {},
  "walls": [{"name": "back", "point_m": {"x": 0}, "normal": {"x": 1}}],
  "blade": {"start_x_m": 2e-4},
  "populations": [{"name": "spheres"}],
  "insertions": [
    {"random_box": {"region": {"lower_m": {"x": 3e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                    "target_volume_m3": 1e-12, "shares": [{"population": "spheres", "volume_fraction": 1}]}},
    {"lattice": {"region": {"lower_m": {"x": 3e-4, "z": 5e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 6e-4}},
                 "population": "spheres", "spacing_m": 33e-6, "jitter_m": 1e-6}},
    {"explicit_list": {"particles": [{"population": "spheres", "position_m": {"x": 5e-4, "y": 5e-4, "z": 8e-4},
                                      "radius_m": 14.8e-6}]}}
  ],
  "end_time_s": 0.01
})";

CollisionPartners equal_spheres(double density, double youngs, double poisson, double diameter_m) {
  const double r = 0.5 * diameter_m;
  const double mass = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return {0.5 * mass, 0.5 * r, youngs / (2.0 * (1.0 - poisson * poisson))};
}

TEST(ResolveScene, DefaultsAreTable1) {
  const ResolvedScene r = resolve_scene(parse_scene_json(minimal_scene));
  const SimulationConfig& c = r.config;
  ASSERT_EQ(c.materials.size(), 1u);
  const Material& m = c.materials[0];
  EXPECT_EQ(m.name, "pa12");
  EXPECT_DOUBLE_EQ(m.density_kg_per_m3, 1000.0);
  EXPECT_DOUBLE_EQ(m.youngs_modulus_pa, 2.3e6);
  EXPECT_DOUBLE_EQ(m.physical_youngs_modulus_pa, 2.3e9);
  EXPECT_DOUBLE_EQ(m.poisson_ratio, 0.40);
  EXPECT_DOUBLE_EQ(m.friction_coefficient, 0.50);
  EXPECT_DOUBLE_EQ(m.surface_energy_j_per_m2, 0.01e-3);
  EXPECT_DOUBLE_EQ(m.normal_dissipation_s, 1.85e-7);
  EXPECT_DOUBLE_EQ(m.melting_temperature_k, 451.15);
  EXPECT_DOUBLE_EQ(m.transition_width_k, 20.0);
  EXPECT_DOUBLE_EQ(m.heat_capacity_j_per_kg_k, 1200.0);
  EXPECT_DOUBLE_EQ(m.thermal_conductivity_w_per_m_k, 0.12);
  EXPECT_DOUBLE_EQ(m.emissivity, 0.80);
  EXPECT_DOUBLE_EQ(m.latent_heat_j_per_kg, 101.66e3);
  EXPECT_DOUBLE_EQ(m.convection_coefficient_w_per_m2_k, 15.0);
  ASSERT_EQ(c.populations.size(), 1u);
  EXPECT_DOUBLE_EQ(c.populations[0].diameter_min_m, 29.2e-6);
  EXPECT_DOUBLE_EQ(c.populations[0].diameter_max_m, 30.0e-6);
  EXPECT_DOUBLE_EQ(c.populations[0].temperature_k, 393.0);
  EXPECT_EQ(c.models.tangential, TangentialModel::kMindlin);
  EXPECT_EQ(c.models.adhesion, AdhesionModel::kJkr);  // gamma > 0
  EXPECT_TRUE(c.models.thermal_softening);
  EXPECT_DOUBLE_EQ(c.models.modulus_floor_fraction, 0.01);
  EXPECT_EQ(c.models.friction_limit, FrictionLimit::kNetLoad);  // the paper's model
  EXPECT_FALSE(c.models.rolling_resistance.has_value());
  EXPECT_TRUE(c.domain.periodic_y);
  EXPECT_FALSE(c.domain.periodic_x);
  EXPECT_TRUE(std::isinf(c.domain.removal_x_m));
  EXPECT_TRUE(c.planes.empty());
  EXPECT_FALSE(c.blade.has_value());
  EXPECT_EQ(c.gravity_m_per_s2, Vector3(0.0, 0.0, -9.81));
  EXPECT_DOUBLE_EQ(c.time_step.fixed_dt_s, 0.0);
  EXPECT_DOUBLE_EQ(c.time_step.fraction, 0.1);
  EXPECT_DOUBLE_EQ(c.time_step.max_expected_speed_m_per_s, 0.1);
  EXPECT_DOUBLE_EQ(c.guards.max_overlap_ratio, 0.2);
  EXPECT_DOUBLE_EQ(c.guards.max_speed_m_per_s, 10.0);
  EXPECT_EQ(c.guards.check_interval_steps, 100);
  EXPECT_DOUBLE_EQ(c.skin_m, 3.0e-6);
  EXPECT_DOUBLE_EQ(c.end_time_s, 0.01);
  EXPECT_DOUBLE_EQ(r.output.snapshot_interval_s, 1e-3);
  EXPECT_DOUBLE_EQ(r.output.series_interval_s, 1e-4);
  ASSERT_EQ(c.insertions.size(), 1u);
  const auto& box = std::get<RandomBoxInsertion>(c.insertions[0]);
  ASSERT_EQ(box.shares.size(), 1u);
  EXPECT_EQ(box.shares[0].population, 0);
  EXPECT_DOUBLE_EQ(box.shares[0].volume_fraction, 1.0);
  EXPECT_EQ(box.seed, 1u);
}

TEST(ResolveScene, NoSurfaceEnergyMeansNoAdhesionModel) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  scene.add_materials()->set_surface_energy_j_per_m2(0.0);
  EXPECT_EQ(resolve_scene(scene).config.models.adhesion, AdhesionModel::kNone);
  scene.mutable_models()->set_adhesion(v1::ADHESION_MODEL_JKR);
  EXPECT_EQ(resolve_scene(scene).config.models.adhesion, AdhesionModel::kJkr);
}

TEST(ResolveScene, FrictionLimitAndRollingResistanceAsGiven) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  set_scene_field_text(scene, "models.friction_limit", "adhesion_corrected");
  set_scene_field_text(scene, "models.rolling_resistance.friction_coefficient", "0.15");
  const SimulationConfig c = resolve_scene(scene).config;
  EXPECT_EQ(c.models.friction_limit, FrictionLimit::kAdhesionCorrected);
  ASSERT_TRUE(c.models.rolling_resistance.has_value());
  EXPECT_EQ(c.models.rolling_resistance->friction_coefficient, 0.15);
  EXPECT_EQ(c.models.rolling_resistance->damping_ratio, 0.3);  // the default
  EXPECT_EQ(c.models.rolling_resistance->twisting_friction_coefficient, 0.0);
  set_scene_field_text(scene, "models.rolling_resistance.twisting_friction_coefficient", "0.05");
  set_scene_field_text(scene, "models.rolling_resistance.damping_ratio", "0");
  const SimulationConfig d = resolve_scene(scene).config;
  EXPECT_EQ(d.models.rolling_resistance->twisting_friction_coefficient, 0.05);
  EXPECT_EQ(d.models.rolling_resistance->damping_ratio, 0.0);
}

TEST(ResolveScene, TheReposeCalibrationFillsWhatTheSceneLeavesUnset) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  set_scene_field_text(scene, "models.calibration", "CONTACT_CALIBRATION_PAPER");
  const SimulationConfig paper = resolve_scene(scene).config;
  EXPECT_EQ(paper.models.friction_limit, FrictionLimit::kNetLoad);
  EXPECT_FALSE(paper.models.rolling_resistance.has_value());

  set_scene_field_text(scene, "models.calibration", "CONTACT_CALIBRATION_PA12_REPOSE");
  const SimulationConfig repose = resolve_scene(scene).config;
  EXPECT_EQ(repose.models.friction_limit, FrictionLimit::kAdhesionCorrected);
  ASSERT_TRUE(repose.models.rolling_resistance.has_value());
  EXPECT_EQ(repose.models.rolling_resistance->friction_coefficient, 0.8);

  // What the scene sets wins over the calibration.
  set_scene_field_text(scene, "models.friction_limit", "net_load");
  set_scene_field_text(scene, "models.rolling_resistance.friction_coefficient", "0.2");
  const SimulationConfig given = resolve_scene(scene).config;
  EXPECT_EQ(given.models.friction_limit, FrictionLimit::kNetLoad);
  EXPECT_EQ(given.models.rolling_resistance->friction_coefficient, 0.2);
}

TEST(ResolveScene, AWallNormalIsADirectionHoweverLargeItsComponents) {
  // Their squares overflow: the norm would be inf, and the normal zero.
  v1::Scene scene = parse_scene_json(full_scene);
  scene.mutable_walls(0)->mutable_normal()->set_x(1e308);
  scene.mutable_walls(0)->mutable_normal()->set_z(1e308);
  const SimulationConfig c = resolve_scene(scene).config;
  ASSERT_EQ(c.planes.size(), 2u);
  EXPECT_NEAR(c.planes[1].normal.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(c.planes[1].normal.z(), std::sqrt(0.5), 1e-15);
}

TEST(ResolveScene, SubstrateWallsAndBladeDefaults) {
  v1::Scene scene = parse_scene_json(full_scene);
  scene.mutable_populations(0)->set_temperature_k(400.0);
  scene.mutable_walls(0)->mutable_normal()->set_x(2.0);
  scene.mutable_walls(0)->mutable_normal()->set_z(2.0);
  const SimulationConfig c = resolve_scene(scene).config;
  ASSERT_EQ(c.planes.size(), 2u);
  EXPECT_EQ(c.planes[0].name, "substrate");
  EXPECT_EQ(c.planes[0].normal, Vector3::UnitZ());
  EXPECT_DOUBLE_EQ(c.planes[0].point_m.z(), 0.0);
  EXPECT_DOUBLE_EQ(c.planes[0].temperature_k, 443.0);
  EXPECT_EQ(c.planes[1].name, "back");
  EXPECT_NEAR(c.planes[1].normal.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(c.planes[1].normal.norm(), 1.0, 1e-15);
  ASSERT_TRUE(c.blade.has_value());
  EXPECT_DOUBLE_EQ(c.blade->gap_m, 100e-6);
  EXPECT_DOUBLE_EQ(c.blade->thickness_m, 100e-6);
  EXPECT_DOUBLE_EQ(c.blade->speed_m_per_s, 0.05);
  EXPECT_DOUBLE_EQ(c.blade->start_x_m, 2e-4);
  EXPECT_DOUBLE_EQ(c.blade->stop_x_m, 1e-3);           // the domain's upper x
  EXPECT_DOUBLE_EQ(c.blade->height_m, 1e-3 - 100e-6);  // from its lower edge to the domain top
  EXPECT_DOUBLE_EQ(c.blade->temperature_k, 400.0);     // the first population's
}

TEST(ResolveScene, SubstrateHeightMovesTheBlade) {
  v1::Scene scene = parse_scene_json(full_scene);
  scene.mutable_substrate()->set_z_m(1e-4);
  const SimulationConfig c = resolve_scene(scene).config;
  EXPECT_DOUBLE_EQ(c.planes[0].point_m.z(), 1e-4);
  EXPECT_DOUBLE_EQ(c.blade->height_m, 1e-3 - 1e-4 - 100e-6);
}

TEST(ResolveScene, NamesBecomeIndices) {
  v1::Scene scene = parse_scene_json(R"({
    "materials": [{"name": "pa12"}, {"name": "steel", "youngs_modulus_pa": 2e11}],
    "substrate": {"material": "steel"},
    "populations": [{"name": "a", "material": "steel"}, {"name": "b"}],
    "insertions": [{"random_box": {"region": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                                   "target_volume_m3": 1e-12,
                                   "shares": [{"population": "b", "volume_fraction": 1},
                                              {"population": "a", "volume_fraction": 3}]}}],
    "end_time_s": 0.01})");
  const SimulationConfig c = resolve_scene(scene).config;
  EXPECT_EQ(c.planes[0].material, 1);
  EXPECT_EQ(c.populations[0].material, 1);
  EXPECT_EQ(c.populations[1].material, 0);  // empty: the first material
  const auto& box = std::get<RandomBoxInsertion>(c.insertions[0]);
  ASSERT_EQ(box.shares.size(), 2u);
  EXPECT_EQ(box.shares[0].population, 1);
  EXPECT_DOUBLE_EQ(box.shares[0].volume_fraction, 0.25);
  EXPECT_EQ(box.shares[1].population, 0);
  EXPECT_DOUBLE_EQ(box.shares[1].volume_fraction, 0.75);
}

TEST(ResolveScene, RestitutionTargetGivesItsDissipation) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  auto* target = scene.add_materials()->mutable_restitution();
  target->set_coefficient(0.7);
  target->set_impact_speed_m_per_s(0.05);
  const ResolvedScene r = resolve_scene(scene);
  const double a_n = r.config.materials[0].normal_dissipation_s;
  // The reference diameter is the population's mean, (29.2 + 30) / 2 um.
  EXPECT_NEAR(restitution_coefficient(a_n, equal_spheres(1000.0, 2.3e6, 0.4, 29.6e-6), 0.05), 0.7,
              1e-6);
  EXPECT_NEAR(a_n, 4.55e-7, 0.01e-7);
  ASSERT_FALSE(r.derivations.empty());
  EXPECT_NE(r.derivations[0].find("A_n = 4.55"), std::string::npos) << r.derivations[0];
  EXPECT_NE(r.derivations[0].find("= 0.700000"), std::string::npos) << r.derivations[0];
}

TEST(ResolveScene, PaperNumbersForThirtyMicronSpheres) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  auto* target = scene.add_materials()->mutable_restitution();
  target->set_coefficient(0.7);
  target->set_impact_speed_m_per_s(0.05);
  target->set_reference_diameter_m(30e-6);
  EXPECT_NEAR(resolve_scene(scene).config.materials[0].normal_dissipation_s, 4.61e-7, 0.01e-7);
  EXPECT_NEAR(restitution_coefficient(1.85e-7, equal_spheres(1000.0, 2.3e6, 0.4, 30e-6), 0.05),
              0.861, 1e-3);
}

TEST(ResolveScene, ReferenceDiameterIsTheMeanOfTheMaterialsPopulations) {
  v1::Scene scene = parse_scene_json(R"({
    "materials": [{"name": "m", "restitution": {"coefficient": 0.5, "impact_speed_m_per_s": 0.1}},
                  {"name": "unused", "restitution": {"coefficient": 0.5, "impact_speed_m_per_s": 0.1}}],
    "populations": [{"name": "a", "diameter_min_m": 20e-6, "diameter_max_m": 22e-6},
                    {"name": "b", "diameter_min_m": 30e-6, "diameter_max_m": 32e-6}],
    "insertions": [{"random_box": {"region": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                                   "target_volume_m3": 1e-12}}],
    "end_time_s": 0.01})");
  const SimulationConfig c = resolve_scene(scene).config;
  EXPECT_NEAR(c.materials[0].normal_dissipation_s,
              dissipation_for_restitution(0.5, equal_spheres(1000.0, 2.3e6, 0.4, 26e-6), 0.1),
              1e-6 * 1e-7);
  EXPECT_NEAR(c.materials[1].normal_dissipation_s,
              dissipation_for_restitution(0.5, equal_spheres(1000.0, 2.3e6, 0.4, 29.6e-6), 0.1),
              1e-6 * 1e-7);
}

TEST(ResolveScene, TableDissipationReportsItsRestitution) {
  const ResolvedScene r = resolve_scene(parse_scene_json(minimal_scene));
  ASSERT_FALSE(r.derivations.empty());
  EXPECT_NE(r.derivations[0].find("A_n = 1.85e-07 s (Table 1 default)"), std::string::npos)
      << r.derivations[0];
  EXPECT_NE(r.derivations[0].find("restitution 0.8595"), std::string::npos) << r.derivations[0];
}

TEST(ResolveScene, FullSceneIsValid) {
  EXPECT_NO_THROW(resolve_scene(parse_scene_json(full_scene)));
}

TEST(ResolveScene, RangeErrorsSayTheRangeAndTheValue) {
  v1::Scene scene = parse_scene_json(minimal_scene);
  scene.add_materials()->set_poisson_ratio(0.5);
  try {
    resolve_scene(scene);
    FAIL() << "nu = 0.5 accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "materials[0].poisson_ratio: must be in [0, 0.5), got 0.5");
  }
}

TEST(ResolveScene, BoundaryValuesThatAreAllowed) {
  v1::Scene scene = parse_scene_json(full_scene);
  for (const auto& [path, text] : std::vector<std::pair<std::string, std::string>>{
           {"materials[0].poisson_ratio", "0"},
           {"materials[0].friction_coefficient", "0"},
           {"materials[0].surface_energy_j_per_m2", "0"},
           {"materials[0].normal_dissipation_s", "0"},
           {"blade.speed_m_per_s", "0"},
           {"blade.stop_x_m", "2e-4"},
           {"time_step.fraction", "1"},
           {"insertions[1].lattice.spacing_m", "32e-6"},
           {"insertions[2].explicit_list.particles[0].radius_m", "15e-6"},
           {"domain.removal_x_m", "1e-3"}}) {
    set_scene_field_text(scene, path, text);
    // A fraction of 1 resolves the PA12 contact in 3.3 steps, below the stable limit: forced.
    EXPECT_NO_THROW(resolve_scene(scene, {.force_time_step = true})) << path << " = " << text;
  }
}

using test::rejected_path;

TEST(ResolveScene, UnknownEnumNumbersAreRejected) {
  // Proto3 JSON accepts any number for an enum; the scene does not.
  v1::Scene scene = parse_scene_json(minimal_scene);
  scene.mutable_models()->set_adhesion(static_cast<v1::AdhesionModel>(7));
  EXPECT_EQ(rejected_path(scene), "models.adhesion");
  scene = parse_scene_json(minimal_scene);
  scene.mutable_models()->set_tangential(static_cast<v1::TangentialModel>(9));
  EXPECT_EQ(rejected_path(scene), "models.tangential");
  scene = parse_scene_json(minimal_scene);
  scene.mutable_models()->set_friction_limit(static_cast<v1::FrictionLimit>(5));
  EXPECT_EQ(rejected_path(scene), "models.friction_limit");
}

struct InvalidCase {
  std::vector<std::pair<std::string, std::string>> patch;  // --set style assignments
  std::string expected_path;
};

std::ostream& operator<<(std::ostream& out, const InvalidCase& c) {
  for (const auto& [path, text] : c.patch) out << path << "=" << text << " ";
  return out << "-> " << c.expected_path;
}

class InvalidScene : public testing::TestWithParam<InvalidCase> {};

TEST_P(InvalidScene, IsRejectedNamingTheField) {
  v1::Scene scene = parse_scene_json(full_scene);
  for (const auto& [path, text] : GetParam().patch) set_scene_field_text(scene, path, text);
  EXPECT_EQ(rejected_path(scene), GetParam().expected_path);
}

const std::string lattice = "insertions[1].lattice.";
const std::string particle = "insertions[2].explicit_list.particles[0].";
const std::string relaxation = "phases.relaxation.";
const std::string heating = "phases.heating.";

INSTANTIATE_TEST_SUITE_P(
    EveryRule, InvalidScene,
    testing::Values(
        InvalidCase{{{"materials[0].density_kg_per_m3", "0"}}, "materials[0].density_kg_per_m3"},
        InvalidCase{{{"materials[0].youngs_modulus_pa", "-1"}}, "materials[0].youngs_modulus_pa"},
        InvalidCase{{{"materials[0].physical_youngs_modulus_pa", "0"}},
                    "materials[0].physical_youngs_modulus_pa"},
        InvalidCase{{{"materials[0].poisson_ratio", "0.5"}}, "materials[0].poisson_ratio"},
        InvalidCase{{{"materials[0].poisson_ratio", "-0.1"}}, "materials[0].poisson_ratio"},
        InvalidCase{{{"materials[0].friction_coefficient", "-0.1"}},
                    "materials[0].friction_coefficient"},
        InvalidCase{{{"materials[0].surface_energy_j_per_m2", "-1e-5"}},
                    "materials[0].surface_energy_j_per_m2"},
        InvalidCase{{{"materials[0].normal_dissipation_s", "-1e-7"}},
                    "materials[0].normal_dissipation_s"},
        InvalidCase{
            {{"materials[0].restitution", R"({"coefficient": 1, "impact_speed_m_per_s": 0.05})"}},
            "materials[0].restitution.coefficient"},
        InvalidCase{
            {{"materials[0].restitution", R"({"coefficient": 0, "impact_speed_m_per_s": 0.05})"}},
            "materials[0].restitution.coefficient"},
        InvalidCase{{{"materials[0].restitution", R"({"coefficient": 0.7})"}},
                    "materials[0].restitution.impact_speed_m_per_s"},
        InvalidCase{
            {{"materials[0].restitution", R"({"coefficient": 0.7, "impact_speed_m_per_s": 0.05,
                                                      "reference_diameter_m": -1})"}},
            "materials[0].restitution.reference_diameter_m"},
        InvalidCase{{{"materials[0].transition_width_k", "0"}}, "materials[0].transition_width_k"},
        InvalidCase{{{"materials[0].melting_temperature_k", "0"}},
                    "materials[0].melting_temperature_k"},
        InvalidCase{{{"materials[0].emissivity", "1.5"}}, "materials[0].emissivity"},
        InvalidCase{{{"materials[0].density_kg_per_m3", "nan"}}, "materials[0].density_kg_per_m3"},
        InvalidCase{{{"materials[0].youngs_modulus_pa", "inf"}}, "materials[0].youngs_modulus_pa"},
        InvalidCase{{{"gravity_m_per_s2.z", "-inf"}}, "gravity_m_per_s2.z"},
        InvalidCase{{{particle + "velocity_m_per_s.x", "nan"}}, particle + "velocity_m_per_s.x"},
        InvalidCase{{{"materials", R"([{"name": "a"}, {"name": "a"}])"}}, "materials[1].name"},
        InvalidCase{{{"populations[0].material", "nope"}}, "populations[0].material"},
        InvalidCase{{{"populations[0].diameter_min_m", "0"}}, "populations[0].diameter_min_m"},
        InvalidCase{{{"populations[0].diameter_max_m", "20e-6"}}, "populations[0].diameter_max_m"},
        InvalidCase{{{"populations[0].temperature_k", "0"}}, "populations[0].temperature_k"},
        InvalidCase{{{"populations", "[]"}}, "populations"},
        InvalidCase{{{"populations", R"([{"name": "a"}, {"name": "a"}])"}}, "populations[1].name"},
        InvalidCase{{{"insertions", "[]"}}, "insertions"},
        InvalidCase{{{"insertions", "[{}]"}}, "insertions[0]"},
        InvalidCase{{{"domain.box.upper_m.x", "0"}}, "domain.box.upper_m.x"},
        InvalidCase{{{"domain.box.upper_m.z", "-1"}}, "domain.box.upper_m.z"},
        InvalidCase{{{"domain.box.upper_m.y", "60e-6"}}, "domain.periodic_y"},
        InvalidCase{{{"domain.periodic_x", "true"}, {"domain.box.upper_m.x", "60e-6"}},
                    "domain.periodic_x"},
        InvalidCase{{{"domain.periodic_x", "true"}, {"skin_m", "0.5e-3"}}, "domain.periodic_x"},
        InvalidCase{{{"domain.removal_x_m", "2e-3"}}, "domain.removal_x_m"},
        InvalidCase{{{"domain.removal_x_m", "0"}}, "domain.removal_x_m"},
        InvalidCase{{{"skin_m", "0"}}, "skin_m"},
        InvalidCase{{{"models.modulus_floor_fraction", "0"}}, "models.modulus_floor_fraction"},
        InvalidCase{{{"time_step.fraction", "0"}}, "time_step.fraction"},
        InvalidCase{{{"time_step.fraction", "1.5"}}, "time_step.fraction"},
        InvalidCase{{{"time_step.fixed_dt_s", "-1e-7"}}, "time_step.fixed_dt_s"},
        InvalidCase{{{"time_step.max_expected_speed_m_per_s", "0"}},
                    "time_step.max_expected_speed_m_per_s"},
        InvalidCase{{{"end_time_s", "0"}}, "end_time_s"},
        InvalidCase{{{"output.snapshot_interval_s", "0"}}, "output.snapshot_interval_s"},
        InvalidCase{{{"output.series_interval_s", "-1"}}, "output.series_interval_s"},
        InvalidCase{{{"guards.max_overlap_ratio", "0"}}, "guards.max_overlap_ratio"},
        InvalidCase{{{"guards.max_speed_m_per_s", "0"}}, "guards.max_speed_m_per_s"},
        InvalidCase{{{"guards.check_interval_steps", "0"}}, "guards.check_interval_steps"},
        InvalidCase{{{"substrate.material", "x"}}, "substrate.material"},
        InvalidCase{{{"substrate.z_m", "2e-3"}}, "substrate.z_m"},
        InvalidCase{{{"substrate.temperature_k", "-1"}}, "substrate.temperature_k"},
        InvalidCase{{{"walls[0].normal", "{}"}}, "walls[0].normal"},
        InvalidCase{{{"walls[0].point_m.x", "-1"}}, "walls[0].point_m.x"},
        InvalidCase{{{"walls[0].material", "x"}}, "walls[0].material"},
        InvalidCase{{{"walls[0].temperature_k", "0"}}, "walls[0].temperature_k"},
        InvalidCase{{{"walls[0].name", "substrate"}}, "walls[0].name"},
        InvalidCase{{{"walls[0].name", "blade"}}, "walls[0].name"},
        InvalidCase{{{"walls[0].name", "left/side"}}, "walls[0].name"},
        InvalidCase{{{"walls[0].name", "x\001y"}}, "walls[0].name"},  // an HDF5 name cut short
        InvalidCase{{{"blade.gap_m", "0"}}, "blade.gap_m"},
        InvalidCase{{{"blade.thickness_m", "0"}}, "blade.thickness_m"},
        InvalidCase{{{"blade.speed_m_per_s", "-0.01"}}, "blade.speed_m_per_s"},
        InvalidCase{{{"blade.stop_x_m", "1e-4"}}, "blade.stop_x_m"},
        InvalidCase{{{"blade.height_m", "0"}}, "blade.height_m"},
        InvalidCase{{{"blade.gap_m", "2e-3"}},
                    "blade.gap_m"},  // the default height would turn negative
        InvalidCase{{{"blade.material", "x"}}, "blade.material"},
        InvalidCase{{{"blade.temperature_k", "0"}}, "blade.temperature_k"},
        InvalidCase{{{"blade.start_time_s", "-1"}}, "blade.start_time_s"},
        InvalidCase{{{"insertions[0].random_box.target_volume_m3", "0"}},
                    "insertions[0].random_box.target_volume_m3"},
        InvalidCase{{{"insertions[0].random_box.region.lower_m.x", "-1e-4"}},
                    "insertions[0].random_box.region.lower_m.x"},
        InvalidCase{{{"insertions[0].random_box.region.upper_m.z", "1.5e-3"}},
                    "insertions[0].random_box.region.upper_m.z"},
        InvalidCase{{{"insertions[0].random_box.region.upper_m.z", "0"}},
                    "insertions[0].random_box.region.upper_m.z"},
        InvalidCase{{{"insertions[0].random_box.region.upper_m.z", "20e-6"}},
                    "insertions[0].random_box.region.upper_m.z"},  // thinner than a sphere
        InvalidCase{{{"insertions[0].random_box.shares[0].volume_fraction", "0"}},
                    "insertions[0].random_box.shares[0].volume_fraction"},
        InvalidCase{{{"insertions[0].random_box.shares[0].population", "x"}},
                    "insertions[0].random_box.shares[0].population"},
        InvalidCase{{{"insertions[0].random_box.max_attempts", "0"}},
                    "insertions[0].random_box.max_attempts"},
        InvalidCase{{{lattice + "spacing_m", "31e-6"}}, lattice + "spacing_m"},  // < 30 + 2 x 1 um
        InvalidCase{{{lattice + "jitter_m", "-1e-6"}}, lattice + "jitter_m"},
        InvalidCase{{{lattice + "velocity_amplitude_m_per_s", "-1"}},
                    lattice + "velocity_amplitude_m_per_s"},
        InvalidCase{{{lattice + "max_count", "0"}}, lattice + "max_count"},
        InvalidCase{{{lattice + "population", "x"}}, lattice + "population"},
        InvalidCase{{{lattice + "region.upper_m.y", "2e-3"}}, lattice + "region.upper_m.y"},
        InvalidCase{{{lattice + "region.upper_m.z", "5.2e-4"}},
                    lattice + "region.upper_m.z"},  // no site
        InvalidCase{{{particle + "radius_m", "20e-6"}}, particle + "radius_m"},
        InvalidCase{{{particle + "radius_m", "10e-6"}}, particle + "radius_m"},
        InvalidCase{{{particle + "position_m.z", "1.1e-3"}}, particle + "position_m.z"},
        InvalidCase{{{particle + "temperature_k", "0"}}, particle + "temperature_k"},
        InvalidCase{{{particle + "population", "x"}}, particle + "population"},
        InvalidCase{{{"insertions[2].explicit_list.particles", "[]"}},
                    "insertions[2].explicit_list.particles"},
        // the phases block (scene_phases_test.cpp has the rest)
        InvalidCase{{{"phases.check_interval_steps", "0"}}, "phases.check_interval_steps"},
        InvalidCase{{{"phases.check_interval_steps", "10000000"}}, "phases.check_interval_steps"},
        InvalidCase{{{"phases.settling.min_time_s", "-1e-3"}}, "phases.settling.min_time_s"},
        InvalidCase{{{"phases.settling.min_time_s", "0.02"}}, "phases.settling.min_time_s"},
        InvalidCase{{{relaxation + "kinetic_energy_ratio", "0"}},
                    relaxation + "kinetic_energy_ratio"},
        InvalidCase{{{relaxation + "kinetic_energy_ratio", "1.5"}},
                    relaxation + "kinetic_energy_ratio"},
        InvalidCase{{{relaxation + "max_time_s", "0"}}, relaxation + "max_time_s"},
        InvalidCase{{{"phases.relaxation", R"({"max_time_s": "Infinity"})"}},
                    relaxation + "max_time_s"},
        // The ratio's scale is sum m |g| d.
        InvalidCase{{{"phases", "{}"}, {"gravity_m_per_s2", R"({"z": 0})"}},
                    relaxation + "kinetic_energy_ratio"},
        InvalidCase{{{"heat", "{}"}, {heating + "max_rate_k_per_s", "0"}},
                    heating + "max_rate_k_per_s"},
        InvalidCase{{{"heat", "{}"}, {heating + "window_s", "-1"}}, heating + "window_s"},
        InvalidCase{{{"heat", "{}"}, {heating + "max_time_s", "-1"}}, heating + "max_time_s"},
        // Heating is a phase of runs with heat transfer only.
        InvalidCase{{{"phases.heating", "{}"}}, "phases.heating"}));

}  // namespace
}  // namespace powderdem::scene
