#pragma once
// Clamping and masking that compile to min/max/and instructions, never to branches. Where the
// outcome is unpredictable (which radiation pairs lie past the cut-off), GCC's branchy code for
// std::min, std::max and ?: flushed the pipeline often enough to double a loop's cost.

#include <algorithm>
#include <bit>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace powderdem {

// value clamped to [low, high]; a NaN value gives low.
inline double clamp_branchless(double value, double low, double high) {
#if defined(__SSE2__)
  // maxsd returns its second operand when either is NaN.
  return _mm_cvtsd_f64(
      _mm_min_sd(_mm_max_sd(_mm_set_sd(value), _mm_set_sd(low)), _mm_set_sd(high)));
#else
  return std::min(std::max(low, value), high);
#endif
}

// value where x < limit, else +0.0.
inline double value_where_below(double value, double x, double limit) {
#if defined(__SSE2__)
  return _mm_cvtsd_f64(
      _mm_and_pd(_mm_cmplt_sd(_mm_set_sd(x), _mm_set_sd(limit)), _mm_set_sd(value)));
#else
  return x < limit ? value : 0.0;
#endif
}

// -value where `negate` (0 or 1), else value: a flip of the sign bit.
inline double negated_where(std::uint32_t negate, double value) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(value) ^
                               (static_cast<std::uint64_t>(negate) << 63));
}

// The larger of a and b, NaN if either is: a NaN reaches the check that fails the run, whatever
// the order in which maxima are combined.
inline double max_or_nan(double a, double b) { return b > a || b != b ? b : a; }

}  // namespace powderdem
