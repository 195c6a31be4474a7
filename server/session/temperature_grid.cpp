#include "session/temperature_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

// Bin of `x` in [min, max] split into `bins`, or -1 outside.
int bin_of(double x, double min, double max, int bins) {
  if (!(x >= min && x <= max)) return -1;
  const int bin = static_cast<int>(std::floor((x - min) / (max - min) * bins));
  return std::min(bin, bins - 1);
}

}  // namespace

v1::TemperatureGridSpec resolve_grid(const v1::TemperatureGridSpec& spec, const Domain& domain,
                                     std::string_view field_path) {
  const std::string field(field_path);
  v1::TemperatureGridSpec out;
  out.set_nx(resolve_bins(spec.nx(), kDefaultGridNx, field + ".nx"));
  out.set_nz(resolve_bins(spec.nz(), kDefaultGridNz, field + ".nz"));
  if (static_cast<std::int64_t>(out.nx()) * out.nz() > kMaxGridBins) {
    throw_invalid(field + ".nx",
                  "nx * nz must not exceed " + std::to_string(kMaxGridBins) + " bins");
  }
  const Range x = resolve_range(spec.x_min_m(), spec.x_max_m(), domain.lower_m.x(),
                                domain.upper_m.x(), field, "x");
  const Range z = resolve_range(spec.z_min_m(), spec.z_max_m(), domain.lower_m.z(),
                                domain.upper_m.z(), field, "z");
  out.set_x_min_m(x.min);
  out.set_x_max_m(x.max);
  out.set_z_min_m(z.min);
  out.set_z_max_m(z.max);
  return out;
}

BinnedTemperature bin_temperature(const BodyArrays& bodies, const v1::TemperatureGridSpec& grid) {
  const std::size_t bins =
      static_cast<std::size_t>(grid.nx()) * static_cast<std::size_t>(grid.nz());
  std::vector<double> sum(bins, 0.0);
  BinnedTemperature out{std::vector<double>(bins, std::numeric_limits<double>::quiet_NaN()),
                        std::vector<std::int64_t>(bins, 0)};
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const int ix = bin_of(bodies.position_m(0, i), grid.x_min_m(), grid.x_max_m(), grid.nx());
    const int iz = bin_of(bodies.position_m(2, i), grid.z_min_m(), grid.z_max_m(), grid.nz());
    if (ix < 0 || iz < 0) continue;
    const std::size_t bin = static_cast<std::size_t>(iz) * static_cast<std::size_t>(grid.nx()) +
                            static_cast<std::size_t>(ix);
    sum[bin] += bodies.temperature_k[i];
    ++out.count[bin];
  }
  for (std::size_t bin = 0; bin < bins; ++bin) {
    if (out.count[bin] > 0) {
      out.mean_temperature_k[bin] = sum[bin] / static_cast<double>(out.count[bin]);
    }
  }
  return out;
}

}  // namespace powderdem::server
