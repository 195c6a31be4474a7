#pragma once
// The binned x-z temperature field: each body counts in the bin holding its centre, whatever its
// y, and a bin's value is the mean temperature of its bodies (NaN when it has none). Written into
// the run files with every snapshot of a run with heat transfer, and sent by the server's Query
// and temperature stream, which validate their requests' grids before binning.

#include <cstdint>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/state.hpp"

namespace powderdem::analysis {

inline constexpr int kDefaultTemperatureGridNx = 64;
inline constexpr int kDefaultTemperatureGridNz = 16;

// nx x nz bins of equal size over [x_min_m, x_max_m] x [z_min_m, z_max_m].
struct TemperatureGrid {
  int nx = kDefaultTemperatureGridNx;
  int nz = kDefaultTemperatureGridNz;
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double z_min_m = 0.0;
  double z_max_m = 0.0;

  bool operator==(const TemperatureGrid&) const = default;
};

// nx x nz bins over the domain's x and z extent.
TemperatureGrid domain_temperature_grid(const Domain& domain, int nx = kDefaultTemperatureGridNx,
                                        int nz = kDefaultTemperatureGridNz);

struct BinnedTemperature {
  std::vector<double> mean_temperature_k;  // nz * nx, x fastest
  std::vector<std::int64_t> count;
};

// Bodies outside the ranges are left out; the upper edges belong to the last bins. Throws
// std::invalid_argument for fewer than one bin per axis or a range that is not finite with
// max > min (the server reports those against its request's fields before it gets here).
BinnedTemperature bin_temperature(const BodyArrays& bodies, const TemperatureGrid& grid);

}  // namespace powderdem::analysis
