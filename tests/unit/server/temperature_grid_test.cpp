#include <gtest/gtest.h>

#include <cmath>

#include "protocol/status.hpp"
#include "session/temperature_grid.hpp"

namespace powderdem::server {
namespace {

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

TEST(TemperatureGrid, UnsetRangesSpanTheDomainAndBinsDefault) {
  Domain domain;
  domain.lower_m = Vector3(-1.0, 0.0, 0.5);
  domain.upper_m = Vector3(2.0, 1.0, 4.0);
  EXPECT_EQ(resolve_grid(v1::TemperatureGridSpec(), domain, "g"),
            (analysis::TemperatureGrid{analysis::kDefaultTemperatureGridNx, analysis::kDefaultTemperatureGridNz, -1.0,
                                 2.0, 0.5, 4.0}));
  EXPECT_EQ(resolve_grid(grid(4, 2, 0.0, 1.0, 0.0, 0.0), domain, "g"),
            (analysis::TemperatureGrid{4, 2, 0.0, 1.0, 0.5, 4.0}));
}

TEST(TemperatureGrid, ProtoConversionsKeepEveryField) {
  const v1::TemperatureGridSpec spec = grid(4, 2, -1.0, 1.0, 0.5, 3.0);
  EXPECT_EQ(from_proto(spec), (analysis::TemperatureGrid{4, 2, -1.0, 1.0, 0.5, 3.0}));
  EXPECT_EQ(to_proto(from_proto(spec)).SerializeAsString(), spec.SerializeAsString());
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
