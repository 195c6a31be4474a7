#include <gtest/gtest.h>

#include <cmath>

#include "protocol/status.hpp"
#include "session/temperature_grid.hpp"

namespace powderdem::server {
namespace {

BodyArrays bodies_at(const std::vector<Vector3>& positions,
                     const std::vector<double>& temperatures) {
  BodyArrays bodies;
  const auto n = static_cast<Eigen::Index>(positions.size());
  bodies.position_m.resize(3, n);
  bodies.temperature_k.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    bodies.id.push_back(i);
    bodies.position_m.col(i) = positions[static_cast<std::size_t>(i)];
    bodies.temperature_k[i] = temperatures[static_cast<std::size_t>(i)];
  }
  return bodies;
}

v1::TemperatureGridSpec grid(int nx, int nz, double x0, double x1, double z0, double z1) {
  v1::TemperatureGridSpec g;
  g.set_nx(nx);
  g.set_nz(nz);
  g.set_x_min_m(x0);
  g.set_x_max_m(x1);
  g.set_z_min_m(z0);
  g.set_z_max_m(z1);
  return g;
}

// A 3 x 2 grid over x in [0, 3], z in [0, 2]: bins of 1 x 1, x fastest.
TEST(TemperatureGrid, MatchesAHandComputation) {
  const BodyArrays bodies = bodies_at(
      {
          {0.5, 9.0, 0.5},   // bin (0, 0); y does not matter
          {0.2, -4.0, 0.9},  // bin (0, 0)
          {2.5, 0.0, 0.5},   // bin (2, 0)
          {1.5, 0.0, 1.5},   // bin (1, 1)
          {3.0, 0.0, 2.0},   // upper edges: bin (2, 1)
          {3.1, 0.0, 1.0},   // outside in x
          {1.0, 0.0, -0.1},  // outside in z
      },
      {400.0, 420.0, 300.0, 350.0, 500.0, 1000.0, 1000.0});
  const BinnedTemperature field = bin_temperature(bodies, grid(3, 2, 0.0, 3.0, 0.0, 2.0));
  ASSERT_EQ(field.mean_temperature_k.size(), 6u);
  const std::vector<std::int64_t> counts = {2, 0, 1, 0, 1, 1};
  EXPECT_EQ(field.count, counts);
  EXPECT_DOUBLE_EQ(field.mean_temperature_k[0], 410.0);
  EXPECT_TRUE(std::isnan(field.mean_temperature_k[1]));
  EXPECT_DOUBLE_EQ(field.mean_temperature_k[2], 300.0);
  EXPECT_TRUE(std::isnan(field.mean_temperature_k[3]));
  EXPECT_DOUBLE_EQ(field.mean_temperature_k[4], 350.0);
  EXPECT_DOUBLE_EQ(field.mean_temperature_k[5], 500.0);
}

TEST(TemperatureGrid, UnsetRangesSpanTheDomainAndBinsDefault) {
  Domain domain;
  domain.lower_m = Vector3(-1.0, 0.0, 0.5);
  domain.upper_m = Vector3(2.0, 1.0, 4.0);
  const v1::TemperatureGridSpec resolved = resolve_grid(v1::TemperatureGridSpec(), domain, "g");
  EXPECT_EQ(resolved.nx(), kDefaultGridNx);
  EXPECT_EQ(resolved.nz(), kDefaultGridNz);
  EXPECT_EQ(resolved.x_min_m(), -1.0);
  EXPECT_EQ(resolved.x_max_m(), 2.0);
  EXPECT_EQ(resolved.z_min_m(), 0.5);
  EXPECT_EQ(resolved.z_max_m(), 4.0);
  const v1::TemperatureGridSpec given = resolve_grid(grid(4, 2, 0.0, 1.0, 0.0, 0.0), domain, "g");
  EXPECT_EQ(given.x_max_m(), 1.0);
  EXPECT_EQ(given.z_max_m(), 4.0);
}

TEST(TemperatureGrid, BadSpecsNameTheirField) {
  const Domain domain;
  auto field_of = [&](const v1::TemperatureGridSpec& spec) {
    try {
      resolve_grid(spec, domain, "query.temperature_grid");
    } catch (const RequestError& e) {
      EXPECT_EQ(e.code(), v1::STATUS_CODE_INVALID_ARGUMENT);
      return e.field_path();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field_of(grid(-1, 2, 0, 0, 0, 0)), "query.temperature_grid.nx");
  EXPECT_EQ(field_of(grid(2, -3, 0, 0, 0, 0)), "query.temperature_grid.nz");
  EXPECT_EQ(field_of(grid(4096, 4096, 0, 0, 0, 0)), "query.temperature_grid.nx");
  EXPECT_EQ(field_of(grid(2, 2, 1.0, 0.5, 0, 0)), "query.temperature_grid.x_min_m");
  EXPECT_EQ(field_of(grid(2, 2, 0, 0, 0, std::nan(""))), "query.temperature_grid.z_max_m");
}

}  // namespace
}  // namespace powderdem::server
