#include "powderdem/analysis/temperature_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace powderdem::analysis {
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

// A 3 x 2 grid over x in [0, 3], z in [0, 2]: bins of 1 x 1, x fastest.
TEST(TemperatureField, MatchesAHandComputation) {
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
  const BinnedTemperature field = bin_temperature(bodies, {3, 2, 0.0, 3.0, 0.0, 2.0});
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

TEST(TemperatureField, TheDomainGridSpansTheDomainsXAndZ) {
  Domain domain;
  domain.lower_m = Vector3(-1.0, 0.0, 0.5);
  domain.upper_m = Vector3(2.0, 1.0, 4.0);
  EXPECT_EQ(domain_temperature_grid(domain), (TemperatureGrid{64, 16, -1.0, 2.0, 0.5, 4.0}));
}

TEST(TemperatureField, RefusesGridsWithoutBinsOrExtent) {
  const BodyArrays bodies = bodies_at({{0.5, 0.0, 0.5}}, {400.0});
  EXPECT_THROW(bin_temperature(bodies, {0, 2, 0.0, 1.0, 0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(bin_temperature(bodies, {2, -1, 0.0, 1.0, 0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(bin_temperature(bodies, {2, 2, 1.0, 1.0, 0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(bin_temperature(bodies, {2, 2, 0.0, 1.0, 0.0, std::nan("")}), std::invalid_argument);
}

}  // namespace
}  // namespace powderdem::analysis
