// Clump shapes in scenes: shape files and their checks, inline libraries, bundled libraries by
// name, explicit clumps, and the insertion margins that clumps widen.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "powderdem/errors.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/scene/shapes.hpp"
#include "powderdem_test/rejected_path.hpp"

namespace powderdem::scene {
namespace {

ClumpShape two_spheres() {
  return make_clump_shape("pair", {Vector3(0, 0, -4e-6), Vector3(0, 0, 4e-6)}, {6e-6, 6e-6}, 64,
                          2000);
}

using test::rejected_path;

v1::Scene clump_scene() {
  v1::Scene scene = parse_scene_json(R"({
    "populations": [{"name": "spheres"}, {"name": "clumps"}],
    "insertions": [{"random_box": {"region": {"upper_m": {"x": 1e-3, "y": 1e-3, "z": 3e-4}},
                                   "target_volume_m3": 1e-12,
                                   "shares": [{"population": "spheres", "volume_fraction": 0.5},
                                              {"population": "clumps", "volume_fraction": 0.5}]}}],
    "end_time_s": 0.01
  })");
  *scene.mutable_populations(1)->mutable_shape_library()->add_shapes() = to_proto(two_spheres());
  return scene;
}

TEST(ShapeFiles, RoundTripThroughJson) {
  const ClumpShape shape = two_spheres();
  const v1::ClumpShape message = parse_shape_json(shape_to_json(to_proto(shape)));
  const ClumpShape back = from_proto(message, "shape");
  ASSERT_EQ(back.sphere_count(), 2u);
  EXPECT_EQ(back.sphere_offset[1], shape.sphere_offset[1]);
  EXPECT_EQ(back.sphere_radius[0], shape.sphere_radius[0]);
  EXPECT_EQ(back.principal_inertia_per_density, shape.principal_inertia_per_density);
  EXPECT_NEAR(back.bounding_radius, shape.bounding_radius, 1e-15);
}

TEST(ShapeFiles, EveryValueIsCheckedWithItsPath) {
  const v1::ClumpShape good = to_proto(two_spheres());
  auto path_of = [](const v1::ClumpShape& shape) -> std::string {
    try {
      from_proto(shape, "s");
    } catch (const ConfigError& e) {
      return e.field_path();
    }
    return "";
  };
  EXPECT_EQ(path_of(good), "");
  v1::ClumpShape bad = good;
  bad.mutable_spheres(1)->set_radius(-0.1);
  EXPECT_EQ(path_of(bad), "s.spheres[1].radius");
  bad = good;
  bad.mutable_spheres(1)->set_radius(1e-308);  // it set a time step of 0
  EXPECT_EQ(path_of(bad), "s.spheres[1].radius");
  bad = good;
  bad.mutable_spheres(0)->mutable_offset()->set_x(5.0);
  EXPECT_EQ(path_of(bad), "s.spheres[0].offset");
  bad = good;
  bad.set_volume(2.0);  // not scaled to d = 1
  EXPECT_EQ(path_of(bad), "s.volume");
  bad = good;
  bad.mutable_principal_inertia_per_density()->set_y(0.0);
  EXPECT_EQ(path_of(bad), "s.principal_inertia_per_density.y");
  bad = good;
  bad.clear_spheres();
  EXPECT_EQ(path_of(bad), "s.spheres");
  EXPECT_THROW(parse_shape_json(R"({"name": "x", "spheres": [{"radius": 0.5, "colour": 1}]})"),
               ConfigError);
}

TEST(ShapeScenes, AnInlineLibraryMakesAClumpPopulation) {
  const ResolvedScene r = resolve_scene(clump_scene());
  ASSERT_EQ(r.config.populations.size(), 2u);
  EXPECT_FALSE(r.config.populations[0].clumps());
  ASSERT_TRUE(r.config.populations[1].clumps());
  EXPECT_EQ(r.config.populations[1].shapes[0].sphere_count(), 2u);

  v1::Scene scene = clump_scene();
  scene.mutable_populations(1)
      ->mutable_shape_library()
      ->mutable_shapes(0)
      ->mutable_spheres(0)
      ->set_radius(0.0);
  EXPECT_EQ(rejected_path(scene), "populations[1].shape_library.shapes[0].spheres[0].radius");
}

TEST(ShapeScenes, ALatticeOfClumpsNeedsRoomForTheirBoundingSpheres) {
  v1::Scene scene = clump_scene();
  auto* lattice = scene.add_insertions()->mutable_lattice();
  lattice->set_population("clumps");
  lattice->mutable_region()->mutable_upper_m()->set_x(1e-3);
  lattice->mutable_region()->mutable_upper_m()->set_y(1e-3);
  lattice->mutable_region()->mutable_lower_m()->set_z(4e-4);
  lattice->mutable_region()->mutable_upper_m()->set_z(6e-4);
  lattice->set_spacing_m(31e-6);  // room for spheres of 30 um, not for the clump's bounding sphere
  EXPECT_EQ(rejected_path(scene), "insertions[1].lattice.spacing_m");
  lattice->set_spacing_m(2.0 * two_spheres().bounding_radius * 30e-6 + 1e-6);
  EXPECT_EQ(rejected_path(scene), "");
}

TEST(ShapeScenes, ExplicitClumpsTakeAShapeAndAnOrientation) {
  v1::Scene scene = clump_scene();
  auto* p = scene.add_insertions()->mutable_explicit_list()->add_particles();
  p->set_population("clumps");
  p->set_radius_m(15e-6);
  p->mutable_position_m()->set_x(5e-4);
  p->mutable_position_m()->set_y(5e-4);
  p->mutable_position_m()->set_z(5e-4);
  p->mutable_orientation()->set_w(0.0);
  p->mutable_orientation()->set_x(1.0002);  // normalised on load
  const ResolvedScene r = resolve_scene(scene);
  const auto& e = std::get<ExplicitInsertion>(r.config.insertions.back());
  EXPECT_NEAR(e.particles[0].orientation.x(), 1.0, 1e-15);
  p->mutable_orientation()->set_x(1.1);
  EXPECT_EQ(rejected_path(scene), "insertions[1].explicit_list.particles[0].orientation");
  p->mutable_orientation()->set_x(1.0);
  p->set_shape(1);
  EXPECT_EQ(rejected_path(scene), "insertions[1].explicit_list.particles[0].shape");
  p->set_shape(0);
  p->set_population("spheres");
  p->set_radius_m(14.8e-6);
  EXPECT_EQ(rejected_path(scene), "insertions[1].explicit_list.particles[0].orientation");
}

// Explicit clumps are checked by their spheres as the engine places them: spheres that overlap
// are refused naming both particles and both spheres, bounding spheres that overlap are not.
TEST(ShapeScenes, ExplicitClumpsOverlapByTheirSpheres) {
  const ClumpShape shape = two_spheres();
  const double d = 30e-6;
  const Vector3 first(5e-4, 5e-4, 5e-4);
  const Vector3 axis = d * (shape.sphere_offset[1] - shape.sphere_offset[0]);
  const Vector3 across = axis.unitOrthogonal() * (2.02 * d * shape.sphere_radius[0]);
  ASSERT_LT(across.norm(), 2.0 * d * shape.bounding_radius);  // the bounding spheres overlap
  auto scene_with = [&](const Vector3& second, const std::string& second_population) {
    v1::Scene scene = clump_scene();
    auto* list = scene.add_insertions()->mutable_explicit_list();
    const Vector3 at[2] = {first, second};
    const std::string population[2] = {"clumps", second_population};
    for (int k = 0; k < 2; ++k) {
      auto* p = list->add_particles();
      p->set_population(population[k]);
      p->set_radius_m(population[k] == "clumps" ? 0.5 * d : 14.8e-6);
      p->mutable_position_m()->set_x(at[k].x());
      p->mutable_position_m()->set_y(at[k].y());
      p->mutable_position_m()->set_z(at[k].z());
    }
    return scene;
  };
  auto refusal = [](const v1::Scene& scene) -> std::string {
    try {
      resolve_scene(scene);
    } catch (const ConfigError& e) {
      return e.field_path() + ": " + e.what();
    }
    return "";
  };
  EXPECT_EQ(refusal(scene_with(first + across, "clumps")), "");
  const std::string end_to_end = refusal(scene_with(first + axis, "clumps"));
  EXPECT_EQ(end_to_end.rfind("insertions[1].explicit_list.particles[1]: ", 0), 0u) << end_to_end;
  EXPECT_NE(end_to_end.find("overlaps insertions[1].explicit_list.particles[0] (its sphere 0 and "
                            "the other's sphere "),
            std::string::npos)
      << end_to_end;
  const std::string sphere_in_clump =
      refusal(scene_with(first + d * shape.sphere_offset[0], "spheres"));
  EXPECT_NE(sphere_in_clump.find("(with its sphere 0)"), std::string::npos) << sphere_in_clump;
}

TEST(BundledShapes, ALibraryIsADirectoryOfShapeFilesReadByName) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("powderdem-shapes-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "demo");
  for (const char* name : {"b.json", "a.json"}) {
    v1::ClumpShape shape = to_proto(two_spheres());
    shape.set_name(name);
    std::ofstream(dir / "demo" / name) << shape_to_json(shape);
  }
  const std::vector<ClumpShape> shapes = load_bundled_shapes("demo", "p", dir);
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_EQ(shapes[0].name, "a.json");  // file-name order
  try {
    load_bundled_shapes("missing", "populations[0].bundled_shapes", dir);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field_path(), "populations[0].bundled_shapes");
    EXPECT_NE(std::string(e.what()).find("available: demo"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_bundled_shapes("../demo", "p", dir), ConfigError);
  std::ofstream(dir / "demo" / "c.json") << R"({"name": "broken", "spheres": []})";
  try {
    load_bundled_shapes("demo", "p", dir);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field_path(), "p.c.json.spheres");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace powderdem::scene
