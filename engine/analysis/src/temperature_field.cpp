#include "powderdem/analysis/temperature_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace powderdem::analysis {

namespace {

void check_axis(int bins, double min, double max, const char* axis) {
  if (bins < 1) throw std::invalid_argument(std::string("temperature grid: n") + axis + " < 1");
  if (!(std::isfinite(min) && std::isfinite(max) && max > min)) {
    throw std::invalid_argument(std::string("temperature grid: the ") + axis +
                                " range must be finite with max > min");
  }
}

// Bin of `x` in [min, max] split into `bins`, or -1 outside.
int bin_of(double x, double min, double max, int bins) {
  if (!(x >= min && x <= max)) return -1;
  const int bin = static_cast<int>(std::floor((x - min) / (max - min) * bins));
  return std::min(bin, bins - 1);
}

}  // namespace

TemperatureGrid domain_temperature_grid(const Domain& domain, int nx, int nz) {
  return {nx, nz, domain.lower_m.x(), domain.upper_m.x(), domain.lower_m.z(), domain.upper_m.z()};
}

BinnedTemperature bin_temperature(const BodyArrays& bodies, const TemperatureGrid& grid) {
  check_axis(grid.nx, grid.x_min_m, grid.x_max_m, "x");
  check_axis(grid.nz, grid.z_min_m, grid.z_max_m, "z");
  const std::size_t bins = static_cast<std::size_t>(grid.nx) * static_cast<std::size_t>(grid.nz);
  std::vector<double> sum(bins, 0.0);
  BinnedTemperature out{std::vector<double>(bins, std::numeric_limits<double>::quiet_NaN()),
                        std::vector<std::int64_t>(bins, 0)};
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const int ix = bin_of(bodies.position_m(0, i), grid.x_min_m, grid.x_max_m, grid.nx);
    const int iz = bin_of(bodies.position_m(2, i), grid.z_min_m, grid.z_max_m, grid.nz);
    if (ix < 0 || iz < 0) continue;
    const std::size_t bin = static_cast<std::size_t>(iz) * static_cast<std::size_t>(grid.nx) +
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

}  // namespace powderdem::analysis
