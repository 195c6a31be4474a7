// Scene files: strict JSON parsing with field paths in the errors, and the round trip.

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "powderdem/scene/scene.hpp"

namespace powderdem::scene {
namespace {

constexpr const char* rich_scene = R"({
  "name": "rich",
  "description": "every kind of field",
  "domain": {"box": {"lower_m": {"x": -1e-4}, "upper_m": {"x": 2e-3, "y": 1e-3, "z": 1e-3}},
             "periodic_x": false, "periodic_y": true, "removal_x_m": 1.9e-3},
  "materials": [
    {"name": "pa12", "restitution": {"coefficient": 0.7, "impact_speed_m_per_s": 0.05}},
    {"name": "steel", "youngs_modulus_pa": 2e11, "poisson_ratio": 0.3, "normal_dissipation_s": 0}
  ],
  "models": {"tangential": "TANGENTIAL_MODEL_NONE", "adhesion": "ADHESION_MODEL_JKR",
             "thermal_softening": false, "modulus_floor_fraction": 0.05},
  "substrate": {"material": "steel", "z_m": 0, "temperature_k": 443},
  "walls": [{"name": "back", "point_m": {"x": 0}, "normal": {"x": 1}}],
  "blade": {"material": "steel", "gap_m": 1e-4, "start_x_m": 2e-4, "start_time_s": 0.01},
  "populations": [{"name": "spheres", "diameter_min_m": 29.2e-6, "diameter_max_m": 30e-6}],
  "insertions": [
    {"random_box": {"region": {"lower_m": {"x": 3e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                    "target_volume_m3": 1e-12, "shares": [{"population": "spheres", "volume_fraction": 1}],
                    "seed": 18446744073709551615, "max_attempts": 1000}},
    {"lattice": {"region": {"lower_m": {"x": 3e-4, "z": 5e-4}, "upper_m": {"x": 1e-3, "y": 1e-3, "z": 6e-4}},
                 "population": "spheres", "spacing_m": 33e-6, "max_count": 10}},
    {"explicit_list": {"particles": [{"population": "spheres", "position_m": {"x": 5e-4, "y": 5e-4, "z": 8e-4},
                                      "velocity_m_per_s": {"z": -0.1}, "radius_m": 14.8e-6}]}}
  ],
  "gravity_m_per_s2": {"z": -9.81},
  "time_step": {"fixed_dt_s": 1e-7},
  "end_time_s": 0.02,
  "guards": {"check_interval_steps": 10},
  "output": {"snapshot_interval_s": 1e-3},
  "skin_m": 3e-6
})";

ConfigError parse_error(const std::string& json) {
  try {
    parse_scene_json(json);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << json;
  return ConfigError("", "");
}

TEST(SceneJson, RoundTripsEveryField) {
  const v1::Scene scene = parse_scene_json(rich_scene);
  EXPECT_EQ(scene.materials(1).name(), "steel");
  EXPECT_EQ(scene.insertions(0).random_box().seed(), 18446744073709551615ull);
  const std::string json = scene_to_json(scene);
  EXPECT_NE(json.find("\"impact_speed_m_per_s\""), std::string::npos);
  EXPECT_EQ(json.find("impactSpeed"), std::string::npos) << "proto field names, not lowerCamelCase";
  EXPECT_NE(json.find('\n'), std::string::npos) << "pretty printed";
  const v1::Scene again = parse_scene_json(json);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(scene, again)) << json;
}

TEST(SceneJson, KeepsExplicitZerosOfOptionalFields) {
  // An optional field written as 0 differs from one left out (which takes the default).
  const v1::Scene scene = parse_scene_json(R"({"materials": [{"surface_energy_j_per_m2": 0}]})");
  const v1::Scene again = parse_scene_json(scene_to_json(scene));
  ASSERT_TRUE(again.materials(0).has_surface_energy_j_per_m2());
  EXPECT_FALSE(again.materials(0).has_friction_coefficient());
}

TEST(SceneJson, UnknownNestedFieldIsNamed) {
  EXPECT_EQ(parse_error(R"({"blade": {"speeed_m_per_s": 1}})").field_path(),
            "blade.speeed_m_per_s");
}

TEST(SceneJson, UnknownTopLevelFieldIsNamed) {
  const ConfigError e = parse_error(R"({"end_time": 1})");
  EXPECT_EQ(e.field_path(), "end_time");
  EXPECT_NE(std::string(e.what()).find("unknown field"), std::string::npos);
}

TEST(SceneJson, UnknownFieldInRepeatedEntryIsNamedWithIndex) {
  EXPECT_EQ(parse_error(R"({"materials": [{}, {"restitution": {"coef": 1}}]})").field_path(),
            "materials[1].restitution.coef");
}

TEST(SceneJson, WrongTypeNamesTheFieldAndTheExpectedType) {
  const ConfigError e = parse_error(R"({"materials": [{}, {"poisson_ratio": "abc"}]})");
  EXPECT_EQ(e.field_path(), "materials[1].poisson_ratio");
  EXPECT_NE(std::string(e.what()).find("expected a number"), std::string::npos) << e.what();
  EXPECT_EQ(parse_error(R"({"name": 5})").field_path(), "name");
  EXPECT_EQ(parse_error(R"({"domain": {"periodic_x": 1.5}})").field_path(), "domain.periodic_x");
  EXPECT_EQ(parse_error(R"({"insertions": [{"lattice": {"max_count": 1.5}}]})").field_path(),
            "insertions[0].lattice.max_count");
  EXPECT_EQ(parse_error(R"({"blade": 3})").field_path(), "blade");
}

TEST(SceneJson, UnknownEnumNameListsTheValues) {
  const ConfigError e = parse_error(R"({"models": {"adhesion": "JKR"}})");
  EXPECT_EQ(e.field_path(), "models.adhesion");
  EXPECT_NE(std::string(e.what()).find("ADHESION_MODEL_JKR"), std::string::npos) << e.what();
}

TEST(SceneJson, BothDissipationFormsAreRejected) {
  EXPECT_EQ(parse_error(R"({"materials": [{"normal_dissipation_s": 1e-7, "restitution": {}}]})")
                .field_path(),
            "materials[0].restitution");
}

TEST(SceneJson, SyntaxErrorsAreReported) {
  EXPECT_EQ(parse_error(R"({"name": "x" "y"})").field_path(), "json");
  EXPECT_EQ(parse_error("").field_path(), "json");
}

TEST(SceneJson, LoadFileReportsUnreadableFileAndFieldErrors) {
  try {
    load_scene_file("/nonexistent/scene.json");
    ADD_FAILURE() << "missing file accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field_path(), "file");
  }
  const auto path = std::filesystem::temp_directory_path() / "powderdem_scene_json_test.json";
  std::ofstream(path) << R"({"guards": {"max_speed": 1}})";
  try {
    load_scene_file(path);
    ADD_FAILURE() << "unknown field accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field_path(), "guards.max_speed");
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace powderdem::scene
