#pragma once
// The temperature grids of requests (Query, the stream settings): validated against their
// field paths and resolved into the io library's grid, which does the binning.

#include <string_view>

#include "powderdem/config.hpp"
#include "powderdem/analysis/temperature_field.hpp"
#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

inline constexpr int kMaxGridBins = 1 << 20;

// The spec with nx, nz defaulted (0) and unset ranges (min = max = 0) spanning the domain.
// INVALID_ARGUMENT naming `field_path`.nx etc. for negative or too many bins, non-finite values
// and empty or inverted ranges.
analysis::TemperatureGrid resolve_grid(const v1::TemperatureGridSpec& spec, const Domain& domain,
                                 std::string_view field_path);

// Field for field, for a grid already resolved: nothing is defaulted or checked.
v1::TemperatureGridSpec to_proto(const analysis::TemperatureGrid& grid);
analysis::TemperatureGrid from_proto(const v1::TemperatureGridSpec& grid);

}  // namespace powderdem::server
