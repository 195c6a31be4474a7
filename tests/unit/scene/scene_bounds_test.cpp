// The bounds of limits.hpp and the rules that keep a scene's work and memory finite: each refusal
// names the field and states the limit; values inside the bounds still resolve.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "powderdem/collision.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/time_step.hpp"

namespace powderdem::scene {
namespace {

// Non-periodic, so that large skins and boxes reach the rule under test first.
constexpr const char* base_scene = R"({
  "domain": {"box": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 1e-3}}, "periodic_y": false},
  "materials": [{"name": "pa12"}],
  "substrate": {},
  "blade": {"start_x_m": 2e-4},
  "populations": [{"name": "spheres"}],
  "insertions": [
    {"random_box": {"region": {"lower_m": {"x": 3e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                    "target_volume_m3": 1e-12}},
    {"lattice": {"region": {"lower_m": {"x": 3e-4, "z": 5e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 6e-4}},
                 "spacing_m": 33e-6}},
    {"explicit_list": {"particles": [{"position_m": {"x": 5e-4, "y": 5e-4, "z": 8e-4}, "radius_m": 14.8e-6}]}}
  ],
  "end_time_s": 0.01
})";

struct Refusal {
  std::string path;
  std::string reason;
};

// The field path and reason resolve_scene gives, or empty ones when it accepts the scene.
Refusal refusal(const v1::Scene& scene, const ResolveOptions& options = {}) {
  try {
    resolve_scene(scene, options);
  } catch (const ConfigError& e) {
    return {e.field_path(), e.what()};
  }
  return {};
}

v1::Scene patched(const std::vector<std::pair<std::string, std::string>>& patch) {
  v1::Scene scene = parse_scene_json(base_scene);
  for (const auto& [path, text] : patch) set_scene_field_text(scene, path, text);
  return scene;
}

struct BoundCase {
  std::vector<std::pair<std::string, std::string>> patch;
  std::string expected_path;
  std::string limit_text;  // the limit as the message states it
};

std::ostream& operator<<(std::ostream& out, const BoundCase& c) {
  for (const auto& [path, text] : c.patch) out << path << "=" << text << " ";
  return out << "-> " << c.expected_path;
}

class SceneBound : public testing::TestWithParam<BoundCase> {};

TEST_P(SceneBound, IsRefusedNamingTheFieldAndTheLimit) {
  const Refusal r = refusal(patched(GetParam().patch));
  EXPECT_EQ(r.path, GetParam().expected_path) << r.reason;
  EXPECT_NE(r.reason.find(GetParam().limit_text), std::string::npos) << r.reason;
}

std::string many(const std::string& entry, int count) {
  std::string list = "[";
  for (int i = 0; i < count; ++i) list += (i ? ", " : "") + entry;
  return list + "]";
}

std::string named_materials(int count) {
  std::string list = "[";
  for (int i = 0; i < count; ++i)
    list += (i ? ", " : "") + std::string("{\"name\": \"m") + std::to_string(i) + "\"}";
  return list + "]";
}

const std::string random_box = "insertions[0].random_box.";
const std::string lattice = "insertions[1].lattice.";

INSTANTIATE_TEST_SUITE_P(
    EveryBound, SceneBound,
    testing::Values(
        // intervals and counts that drive loops
        BoundCase{
            {{"output.series_interval_s", "1e-300"}}, "output.series_interval_s", "the time step"},
        BoundCase{{{"output.snapshot_interval_s", "1e-9"}},
                  "output.snapshot_interval_s",
                  "the time step"},
        BoundCase{{{"end_time_s", "1000"},
                   {"output.series_interval_s", "1e-5"},
                   {"output.snapshot_interval_s", "1"}},
                  "output.series_interval_s",
                  "more than 1e+07"},
        BoundCase{{{"end_time_s", "1000"}, {"output.series_interval_s", "1"}},
                  "output.snapshot_interval_s",
                  "more than 1e+05"},
        BoundCase{{{"end_time_s", "1e300"}}, "end_time_s", "(2^53)"},
        BoundCase{{{"time_step.fixed_dt_s", "1e-300"}}, "end_time_s", "time_step.fixed_dt_s"},
        BoundCase{{{"guards.check_interval_steps", "10000000"}},
                  "guards.check_interval_steps",
                  "1000000]"},
        BoundCase{{{random_box + "max_attempts", "1000000000000"}},
                  random_box + "max_attempts",
                  "100000000]"},
        BoundCase{{{"guards.max_overlap_ratio", "2"}}, "guards.max_overlap_ratio", "1]"},
        BoundCase{{{"blade.speed_m_per_s", "20"}},
                  "blade.speed_m_per_s",
                  "guards.max_speed_m_per_s (10)"},
        // allocations
        BoundCase{{{random_box + "target_volume_m3", "1e-3"}}, "insertions", "more than 1e+08"},
        BoundCase{{{"domain.box.upper_m.x", "1000"},
                   {"populations[0].diameter_min_m", "1e-9"},
                   {"populations[0].diameter_max_m", "1e-9"},
                   {lattice + "spacing_m", "1e-9"},
                   {lattice + "region.upper_m.x", "999"},
                   {lattice + "max_count", "10"},
                   {"insertions[0].random_box.target_volume_m3", "1e-30"}},
                  lattice + "spacing_m",
                  "more than 1e+08"},
        BoundCase{{{"materials", named_materials(1001)}}, "materials", "at most 1000"},
        BoundCase{{{"walls", many(R"({"normal": {"x": 1}})", 101)}}, "walls", "at most 100"},
        BoundCase{{{"skin_m", "5e-4"}}, "skin_m", "10 x the largest diameter"},
        // finite but absurd magnitudes
        BoundCase{{{"materials[0].density_kg_per_m3", "1e300"}},
                  "materials[0].density_kg_per_m3",
                  "1e+05]"},
        BoundCase{{{"materials[0].youngs_modulus_pa", "1e-300"}},
                  "materials[0].youngs_modulus_pa",
                  "[1, 1e+13]"},
        BoundCase{{{"populations[0].diameter_min_m", "1e-300"}},
                  "populations[0].diameter_min_m",
                  "[1e-09, 1]"},
        BoundCase{{{"populations[0].diameter_max_m", "1e300"}},
                  "populations[0].diameter_max_m",
                  "[1e-09, 1]"},
        BoundCase{
            {{"populations[0].temperature_k", "1e300"}}, "populations[0].temperature_k", "10000]"},
        BoundCase{{{"domain.box.upper_m.x", "1e300"}}, "domain.box.upper_m.x", "1000]"},
        // model coefficients
        BoundCase{{{"models.rolling_resistance.friction_coefficient", "1.5"}},
                  "models.rolling_resistance.friction_coefficient",
                  "[0, 1]"},
        BoundCase{{{"models.rolling_resistance.friction_coefficient", "-0.1"}},
                  "models.rolling_resistance.friction_coefficient",
                  "[0, 1]"},
        BoundCase{{{"models.rolling_resistance.damping_ratio", "2"}},
                  "models.rolling_resistance.damping_ratio",
                  "critical damping"},
        BoundCase{{{"models.rolling_resistance.twisting_friction_coefficient", "-1"}},
                  "models.rolling_resistance.twisting_friction_coefficient",
                  "[0, 1]"},
        // defaults derived from what the user set are reported on it
        BoundCase{{{"blade.gap_m", "2e-3"}}, "blade.gap_m", "domain's top"},
        BoundCase{{{"blade.start_x_m", "2e-3"}}, "blade.start_x_m", "(inside the domain)"},
        // the analyses' columns run from the blade's front: a blade far outside allocated them
        // by the billion
        BoundCase{{{"blade.start_x_m", "-1e5"}}, "blade.start_x_m", "(inside the domain)"},
        BoundCase{{{"blade.stop_x_m", "1e5"}}, "blade.stop_x_m", "(inside the domain)"},
        // speeds: the guard has a ceiling, and a listed particle starts under it
        BoundCase{{{"guards.max_speed_m_per_s", "1e308"}}, "guards.max_speed_m_per_s", "10000]"},
        // two weights of 1e308 summed to inf, and normalised to 0
        BoundCase{{{"insertions[0].random_box.shares", R"([{"volume_fraction": 1e308}])"}},
                  "insertions[0].random_box.shares[0].volume_fraction",
                  "(0, 1e+06]"},
        // a Hertz contact time from a speed near zero would pass any time step
        BoundCase{{{"time_step.max_expected_speed_m_per_s", "1e-308"}},
                  "time_step.max_expected_speed_m_per_s",
                  "[1e-04, 10000]"},
        BoundCase{{{"insertions[2].explicit_list.particles[0].velocity_m_per_s.x", "-11"}},
                  "insertions[2].explicit_list.particles[0].velocity_m_per_s",
                  "guards.max_speed_m_per_s, 10 m/s"},
        BoundCase{
            {{"insertions[2].explicit_list.particles[0].angular_velocity_rad_per_s.z", "1e308"}},
            "insertions[2].explicit_list.particles[0].angular_velocity_rad_per_s",
            "guards.max_speed_m_per_s, 10 m/s"}));

TEST(SceneBounds, TheBaseSceneResolves) {
  EXPECT_EQ(refusal(parse_scene_json(base_scene)).path, "");
}

// A bad population diameter feeds a restitution target's default reference diameter: the error
// is the population's, the field the user set.
TEST(SceneBounds, ABadPopulationDiameterIsReportedOnThePopulation) {
  v1::Scene scene = patched(
      {{"materials[0].restitution", R"({"coefficient": 0.7, "impact_speed_m_per_s": 0.05})"},
       {"populations[0].diameter_min_m", "-30e-6"}});
  EXPECT_EQ(refusal(scene).path, "populations[0].diameter_min_m");
}

// Targets the collision ODE cannot resolve are refused at once, with the smallest one it can.
TEST(SceneBounds, ARestitutionTargetBelowTheSolvableRangeIsRefused) {
  const Refusal r = refusal(patched(
      {{"materials[0].restitution", R"({"coefficient": 1e-9, "impact_speed_m_per_s": 0.05})"}}));
  EXPECT_EQ(r.path, "materials[0].restitution.coefficient");
  EXPECT_NE(r.reason.find("normal_dissipation_s"), std::string::npos) << r.reason;
}

// Every digit of a double, for JSON.
std::string exact(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

// Twenty materials at the smallest solvable targets resolve (each solve is bounded: bisection in a
// fixed bracket); the CLI test takes a hundred.
TEST(SceneBounds, ManyMaterialsNearTheSmallestRestitutionResolve) {
  std::string materials = "[";
  for (int i = 0; i < 20; ++i) {
    materials += (i ? ", " : "") + std::string("{\"name\": \"m") + std::to_string(i) +
                 "\", \"restitution\": {\"coefficient\": " +
                 exact(minimum_restitution() * (1.0 + 0.01 * i)) +
                 ", \"impact_speed_m_per_s\": 0.05}}";
  }
  v1::Scene scene = patched({{"materials", materials + "]"}});
  const ResolvedScene r = resolve_scene(scene);
  ASSERT_EQ(r.config.materials.size(), 20u);
  for (const Material& m : r.config.materials) EXPECT_GT(m.normal_dissipation_s, 0.0);
}

// A given A_n beyond the solvable range still resolves; its derivation line says so.
TEST(SceneBounds, AHugeGivenDissipationResolvesWithABoundedDerivation) {
  const ResolvedScene r = resolve_scene(patched({{"materials[0].normal_dissipation_s", "1e300"}}));
  EXPECT_NE(r.derivations.front().find("restitution below"), std::string::npos)
      << r.derivations.front();
}

TEST(SceneBounds, OverlappingExplicitSpheresAreRefusedNamingBoth) {
  const std::string particles = "insertions[2].explicit_list.particles";
  v1::Scene scene =
      patched({{particles, R"([{"position_m": {"x": 5e-4, "y": 5e-4, "z": 8e-4}, "radius_m": 15e-6},
                       {"position_m": {"x": 5.2e-4, "y": 5e-4, "z": 8e-4}, "radius_m": 15e-6}])"}});
  const Refusal r = refusal(scene);
  EXPECT_EQ(r.path, particles + "[1]");
  EXPECT_NE(r.reason.find(particles + "[0]"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("guards.max_overlap_ratio"), std::string::npos) << r.reason;
  // Within the guard (a 10 % overlap under the 20 % bound), they are accepted.
  set_scene_field_text(scene, particles + "[1].position_m.x", "5.285e-4");
  EXPECT_EQ(refusal(scene).path, "");
}

TEST(SceneBounds, ExplicitSpheresOverlapAcrossAPeriodicFace) {
  const std::string particles = "insertions[2].explicit_list.particles";
  v1::Scene scene =
      patched({{"domain.periodic_y", "true"},
               {particles, R"([{"position_m": {"x": 5e-4, "y": 5e-6, "z": 8e-4}, "radius_m": 15e-6},
                       {"position_m": {"x": 5e-4, "y": 995e-6, "z": 8e-4}, "radius_m": 15e-6}])"}});
  EXPECT_EQ(refusal(scene).path, particles + "[1]");
}

// The stable limit: a step that resolves the contact in fewer than kMinStepsPerContact steps is
// refused on the field that set it, unless forced, which leaves a warning.
TEST(SceneBounds, ATimeStepBeyondTheStableLimitIsRefusedUnlessForced) {
  const double contact_s =
      estimate_time_step(resolve_scene(parse_scene_json(base_scene)).config).hertz_contact_time_s;
  v1::Scene fixed =
      patched({{"time_step.fixed_dt_s", std::to_string(contact_s / (0.5 * kMinStepsPerContact))}});
  const Refusal r = refusal(fixed);
  EXPECT_EQ(r.path, "time_step.fixed_dt_s");
  EXPECT_NE(r.reason.find("stable limit"), std::string::npos) << r.reason;
  const ResolvedScene forced = resolve_scene(fixed, {.force_time_step = true});
  ASSERT_EQ(forced.warnings.size(), 1u);
  EXPECT_NE(forced.warnings[0].find("time_step.fixed_dt_s"), std::string::npos);
  // Just inside the limit: accepted without a warning.
  v1::Scene inside =
      patched({{"time_step.fixed_dt_s", std::to_string(0.99 * contact_s / kMinStepsPerContact)}});
  EXPECT_TRUE(resolve_scene(inside).warnings.empty());
  // The fraction's step: the whole Rayleigh time resolves the PA12 contact in about 3.3 steps.
  EXPECT_EQ(refusal(patched({{"time_step.fraction", "1"}})).path, "time_step.fraction");
}

}  // namespace
}  // namespace powderdem::scene
