#include <gtest/gtest.h>

#include <array>
#include <optional>
#include <string>

#include "contact/contact_law.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

using test::relatively_near;

// A model switched off must cost nothing: the loop is compiled without it, not branched around it.
TEST(ContactLawSelection, EveryCombinationOfModelsGetsItsOwnInstantiation) {
  for (bool softening : {false, true}) {
    for (TangentialModel tangential : {TangentialModel::kNone, TangentialModel::kMindlin}) {
      for (AdhesionModel adhesion : {AdhesionModel::kNone, AdhesionModel::kJkr}) {
        ContactModels models;
        models.thermal_softening = softening;
        models.tangential = tangential;
        models.adhesion = adhesion;
        const auto flags = contact::with_contact_law(models, []<class Law>() {
          return std::array<bool, 3>{Law::softening, Law::tangential, Law::adhesion};
        });
        EXPECT_EQ(flags, (std::array<bool, 3>{softening, tangential == TangentialModel::kMindlin,
                                              adhesion == AdhesionModel::kJkr}));
      }
    }
  }
}

// The friction limit and rolling resistance pick their own instantiations too; the corrected
// limit only where a JKR contact has a limit to apply, and rolling resistance only with a
// positive coefficient.
TEST(ContactLawSelection, FrictionLimitAndRollingResistanceGetTheirOwnInstantiations) {
  auto flags = [](TangentialModel tangential, AdhesionModel adhesion, FrictionLimit limit,
                  std::optional<RollingResistance> rolling) {
    ContactModels models;
    models.tangential = tangential;
    models.adhesion = adhesion;
    models.friction_limit = limit;
    models.rolling_resistance = rolling;
    return contact::with_contact_law(models, []<class Law>() {
      return std::array<bool, 2>{Law::corrected_limit, Law::rolling};
    });
  };
  using F = std::array<bool, 2>;
  constexpr auto mindlin = TangentialModel::kMindlin;
  constexpr auto jkr = AdhesionModel::kJkr;
  constexpr auto corrected = FrictionLimit::kAdhesionCorrected;
  const RollingResistance rolling{0.1, 0.3, 0.0};
  EXPECT_EQ(flags(mindlin, jkr, FrictionLimit::kNetLoad, std::nullopt), (F{false, false}));
  EXPECT_EQ(flags(mindlin, jkr, corrected, std::nullopt), (F{true, false}));
  EXPECT_EQ(flags(mindlin, AdhesionModel::kNone, corrected, std::nullopt), (F{false, false}));
  EXPECT_EQ(flags(TangentialModel::kNone, jkr, corrected, std::nullopt), (F{false, false}));
  EXPECT_EQ(flags(TangentialModel::kNone, jkr, corrected, rolling), (F{true, true}));
  EXPECT_EQ(flags(mindlin, jkr, FrictionLimit::kNetLoad, rolling), (F{false, true}));
  EXPECT_EQ(flags(mindlin, jkr, corrected, RollingResistance{0.0, 0.3, 0.0}), (F{true, false}));
  EXPECT_EQ(flags(mindlin, jkr, corrected, RollingResistance{0.0, 0.3, 0.1}), (F{true, true}));
}

// A surface energy so high that JKR contacts would hold on from afar: the pair search would list
// nearly every sphere with every other, so the scene is refused on the material's field.
TEST(ContactLawSelection, AnAdhesionReachBeyondTenDiametersIsRefused) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kNone, AdhesionModel::kJkr, false);
  scene.sphere(Vector3::Zero(), Vector3::Zero());
  SimulationConfig config = scene.build();
  Simulation running(config);
  const double accepted = config.materials[0].surface_energy_j_per_m2;
  config.materials[0].surface_energy_j_per_m2 = 1e4;
  auto expect_refused = [](auto&& build) {
    try {
      build();
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field_path(), "materials[0].surface_energy_j_per_m2");
      EXPECT_NE(std::string(e.what()).find("10 x the largest diameter"), std::string::npos)
          << e.what();
    }
  };
  expect_refused([&] { Simulation{config}; });
  // Mid-run, before anything changes: the run goes on as it was.
  expect_refused([&] { running.update_parameters(config); });
  EXPECT_EQ(running.config().materials[0].surface_energy_j_per_m2, accepted);
}

// Two spheres of a material with gamma > 0, touching with an overlap of 1e-12 m: JKR pulls them
// together with (8/3) pi gamma R*; with adhesion off the engine uses the Hertz law, which pushes.
TEST(ContactLawSelection, AdhesionOffMeansNoAttractionDespiteASurfaceEnergy) {
  auto force_on_right_sphere = [](AdhesionModel adhesion) {
    test::SceneBuilder scene;
    scene.models(TangentialModel::kNone, adhesion, false);
    const double centre = test::kRadius - 0.5e-12;
    scene.sphere(Vector3(-centre, 0.0, 0.0), Vector3::Zero());
    scene.sphere(Vector3(centre, 0.0, 0.0), Vector3::Zero());
    Simulation simulation(scene.build());
    EXPECT_GT(simulation.config().materials[0].surface_energy_j_per_m2, 0.0);
    return simulation.bodies().force_n(0, 1);
  };
  const double r_star = 0.5 * test::kRadius;
  EXPECT_TRUE(relatively_near(force_on_right_sphere(AdhesionModel::kJkr),
                              -8.0 / 3.0 * units::pi * test::kSurfaceEnergy * r_star, 1e-3));
  const double rho = 4.0 / 3.0 * test::pa12_effective_modulus() * std::sqrt(r_star);
  EXPECT_TRUE(relatively_near(force_on_right_sphere(AdhesionModel::kNone),
                              rho * std::pow(1e-12, 1.5), 1e-3));
}

}  // namespace
}  // namespace powderdem
