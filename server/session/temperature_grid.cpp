#include "session/temperature_grid.hpp"

#include <cstdint>
#include <string>

#include "protocol/status.hpp"
#include "protocol/validation.hpp"

namespace powderdem::server {

namespace {

struct Range {
  double min;
  double max;
};

Range resolve_range(double min, double max, double domain_min, double domain_max,
                    const std::string& field, std::string_view axis) {
  const std::string min_field = field + "." + std::string(axis) + "_min_m";
  require_finite(min, min_field);
  require_finite(max, field + "." + std::string(axis) + "_max_m");
  if (min == 0.0 && max == 0.0) return {domain_min, domain_max};
  if (!(max > min)) throw_invalid(min_field, "the range must have max > min");
  return {min, max};
}

int resolve_bins(int bins, int fallback, const std::string& field) {
  if (bins < 0) throw_invalid(field, "must be >= 0 (0: " + std::to_string(fallback) + ")");
  return bins == 0 ? fallback : bins;
}

}  // namespace

analysis::TemperatureGrid resolve_grid(const v1::TemperatureGridSpec& spec, const Domain& domain,
                                 std::string_view field_path) {
  const std::string field(field_path);
  analysis::TemperatureGrid out = analysis::domain_temperature_grid(domain);
  out.nx = resolve_bins(spec.nx(), out.nx, field + ".nx");
  out.nz = resolve_bins(spec.nz(), out.nz, field + ".nz");
  if (static_cast<std::int64_t>(out.nx) * out.nz > kMaxGridBins) {
    throw_invalid(field + ".nx",
                  "nx * nz must not exceed " + std::to_string(kMaxGridBins) + " bins");
  }
  const Range x =
      resolve_range(spec.x_min_m(), spec.x_max_m(), out.x_min_m, out.x_max_m, field, "x");
  const Range z =
      resolve_range(spec.z_min_m(), spec.z_max_m(), out.z_min_m, out.z_max_m, field, "z");
  out.x_min_m = x.min;
  out.x_max_m = x.max;
  out.z_min_m = z.min;
  out.z_max_m = z.max;
  return out;
}

v1::TemperatureGridSpec to_proto(const analysis::TemperatureGrid& grid) {
  v1::TemperatureGridSpec out;
  out.set_nx(grid.nx);
  out.set_nz(grid.nz);
  out.set_x_min_m(grid.x_min_m);
  out.set_x_max_m(grid.x_max_m);
  out.set_z_min_m(grid.z_min_m);
  out.set_z_max_m(grid.z_max_m);
  return out;
}

analysis::TemperatureGrid from_proto(const v1::TemperatureGridSpec& grid) {
  return {grid.nx(), grid.nz(), grid.x_min_m(), grid.x_max_m(), grid.z_min_m(), grid.z_max_m()};
}

}  // namespace powderdem::server
