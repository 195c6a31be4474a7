#pragma once
// The binned x-z temperature field: each body counts in the bin holding its centre, whatever its
// y, and a bin's value is the mean temperature of its bodies (NaN when it has none).

#include <cstdint>
#include <string_view>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/state.hpp"
#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

inline constexpr int kDefaultGridNx = 64;
inline constexpr int kDefaultGridNz = 16;
inline constexpr int kMaxGridBins = 1 << 20;

// The spec with nx, nz defaulted (0) and unset ranges (min = max = 0) spanning the domain.
// INVALID_ARGUMENT naming `field_path`.nx etc. for negative or too many bins, non-finite values
// and empty or inverted ranges.
v1::TemperatureGridSpec resolve_grid(const v1::TemperatureGridSpec& spec, const Domain& domain,
                                     std::string_view field_path);

struct BinnedTemperature {
  std::vector<double> mean_temperature_k;  // nz * nx, x fastest
  std::vector<std::int64_t> count;
};

// `grid` must have been resolved. Bodies outside the ranges are left out; the upper edges belong
// to the last bins.
BinnedTemperature bin_temperature(const BodyArrays& bodies, const v1::TemperatureGridSpec& grid);

}  // namespace powderdem::server
