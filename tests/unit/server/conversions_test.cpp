#include "session/conversions.hpp"

#include <gtest/gtest.h>

namespace powderdem::server {
namespace {

Diagnostics with_walls() {
  Diagnostics d;
  d.mean_temperature_k = 400.0;
  d.min_temperature_k = 393.0;
  d.max_temperature_k = 410.0;
  d.wall_loads.push_back({"substrate", Vector3(0.0, 0.0, -1e-7), 2e-6, 3e-9});
  d.wall_loads.push_back({"blade", Vector3(1e-8, 0.0, 0.0), -1e-7, -4e-10});
  return d;
}

TEST(Conversions, TemperaturesAndWallHeatAreFilled) {
  const v1::Diagnostics out = to_proto(with_walls());
  EXPECT_EQ(out.mean_temperature_k(), 400.0);
  EXPECT_EQ(out.min_temperature_k(), 393.0);
  EXPECT_EQ(out.max_temperature_k(), 410.0);
  ASSERT_EQ(out.wall_loads_size(), 2);
  EXPECT_EQ(out.wall_loads(0).name(), "substrate");
  EXPECT_EQ(out.wall_loads(0).force_n().z(), -1e-7);
  EXPECT_EQ(out.wall_loads(0).heat_flow_w(), 2e-6);
  EXPECT_EQ(out.wall_loads(0).heat_in_j(), 3e-9);
  EXPECT_EQ(out.wall_loads(1).heat_flow_w(), -1e-7);
  EXPECT_EQ(out.wall_loads(1).heat_in_j(), -4e-10);
  EXPECT_FALSE(out.has_heat());  // no heat transfer: no heat books
}

TEST(Conversions, HeatBooksAreFilledWithTheirBalance) {
  Diagnostics d = with_walls();
  HeatDiagnostics& h = d.heat.emplace();
  h.heat_content_j = 1.25e-4;
  h.initial_heat_content_j = 1e-4;
  h.heat_from_walls_j = 3e-5;
  h.heat_from_ambient_j = -2e-6;
  h.heat_removed_j = 4e-6;
  h.substrate_heat_flow_w = 2e-6;
  h.max_rate_per_s = 150.0;
  h.updates = 120;
  h.substeps = 3;
  h.mechanics_frozen = true;
  h.frozen_steps = 1000;
  h.freezes = 2;
  const v1::Diagnostics out = to_proto(d);
  ASSERT_TRUE(out.has_heat());
  const v1::HeatDiagnostics& heat = out.heat();
  EXPECT_EQ(heat.heat_content_j(), 1.25e-4);
  EXPECT_EQ(heat.initial_heat_content_j(), 1e-4);
  EXPECT_EQ(heat.heat_from_walls_j(), 3e-5);
  EXPECT_EQ(heat.heat_from_ambient_j(), -2e-6);
  EXPECT_EQ(heat.heat_removed_j(), 4e-6);
  EXPECT_EQ(heat.balance_error_j(), h.balance_error_j());
  EXPECT_NE(heat.balance_error_j(), 0.0);  // these books do not balance: the value is sent as is
  EXPECT_EQ(heat.substrate_heat_flow_w(), 2e-6);
  EXPECT_EQ(heat.max_rate_per_s(), 150.0);
  EXPECT_EQ(heat.updates(), 120);
  EXPECT_EQ(heat.substeps(), 3);
  EXPECT_TRUE(heat.mechanics_frozen());
  EXPECT_EQ(heat.frozen_steps(), 1000);
  EXPECT_EQ(heat.freezes(), 2);
}

}  // namespace
}  // namespace powderdem::server
