#include "thermal/radiation_list.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

namespace powderdem::thermal {

namespace {

// Appends the pairs of `from` whose centres are closer than reach_m to `to`, in from's order,
// with each one's index in `from` to `source` (when given).
void keep_within(const neighbor::SpherePairs& from, const Eigen::Matrix3Xd& position_m,
                 double reach_m, neighbor::SpherePairs& to, std::vector<std::int32_t>* source) {
  const double reach_sq = reach_m * reach_m;
  to.reserve(to.size() + from.size());  // growing by doubling costs more than the spare memory
  for (std::size_t k = 0; k < from.size(); ++k) {
    const Vector3 separation =
        position_m.col(from.b[k]) + from.shift_m[k] - position_m.col(from.a[k]);
    if (separation.squaredNorm() < reach_sq) {
      to.add(from.a[k], from.b[k], from.shift_m[k]);
      if (source) source->push_back(static_cast<std::int32_t>(k));
    }
  }
}

// Offsets of the runs that `sphere` (one side of each pair) makes in a list sorted by it.
std::vector<std::int32_t> run_offsets(std::size_t sphere_count,
                                      const std::vector<std::int32_t>& sphere) {
  std::vector<std::int32_t> first(sphere_count + 1, 0);
  for (const std::int32_t s : sphere) ++first[s + 1];
  for (std::size_t s = 0; s < sphere_count; ++s) first[s + 1] += first[s];
  return first;
}

}  // namespace

void RadiationList::build(const Eigen::Matrix3Xd& position_m,
                          const std::vector<std::int32_t>& owner, const PeriodicBox& box,
                          double reach_m, int threads, neighbor::CellList& cells) {
  // Radius 0 and a margin of reach_m: the search itself keeps the pairs whose centres are
  // closer than reach_m.
  const Eigen::VectorXd no_radius = Eigen::VectorXd::Zero(position_m.cols());
  cells.find_pairs({position_m, no_radius, owner, box, reach_m, threads}, pairs);
  reference_position_m = position_m;
  updates_since_build = 0;
  order();
}

void RadiationList::select(const RadiationList& from, const Eigen::Matrix3Xd& position_m,
                           double reach_m, std::vector<std::int32_t>& source_pair) {
  pairs.clear();
  source_pair.clear();
  keep_within(from.pairs, position_m, reach_m, pairs, &source_pair);
  reference_position_m = position_m;
  index(position_m.cols());
}

void RadiationList::renumber(const std::vector<std::int32_t>& old_sphere) {
  std::vector<std::int32_t> new_index(static_cast<std::size_t>(reference_position_m.cols()), -1);
  for (std::size_t j = 0; j < old_sphere.size(); ++j)
    new_index[old_sphere[j]] = static_cast<std::int32_t>(j);
  neighbor::SpherePairs kept;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::int32_t a = new_index[pairs.a[k]];
    const std::int32_t b = new_index[pairs.b[k]];
    if (a >= 0 && b >= 0) kept.add(a, b, pairs.shift_m[k]);
  }
  pairs = std::move(kept);
  Eigen::Matrix3Xd reference(3, static_cast<Eigen::Index>(old_sphere.size()));
  for (std::size_t j = 0; j < old_sphere.size(); ++j)
    reference.col(static_cast<Eigen::Index>(j)) = reference_position_m.col(old_sphere[j]);
  reference_position_m = std::move(reference);
  order();
}

bool RadiationList::follow_wraps(const Eigen::Matrix3Xd& position_m, const PeriodicBox& box) {
  // A sphere moves far less than half a period between checks, so its displacement from the
  // reference, in periods and rounded, counts its wraps.
  const Eigen::Index n = reference_position_m.cols();
  Eigen::Matrix2Xd wraps = Eigen::Matrix2Xd::Zero(2, n);
  bool any = false;
  for (int axis = 0; axis < 2; ++axis) {
    if (!box.periodic(axis)) continue;
    const double period = box.length()[axis];
    for (Eigen::Index s = 0; s < n; ++s) {
      const double w = std::round((position_m(axis, s) - reference_position_m(axis, s)) / period);
      if (w == 0.0) continue;
      wraps(axis, s) = w;
      reference_position_m(axis, s) += w * period;
      any = true;
    }
  }
  if (!any) return false;
  // A pair with a wrapped sphere takes the shift a search would now find. The list holds each
  // pair of spheres once, so its order by (a, b, shift) is kept.
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (wraps.col(pairs.a[k]).isZero() && wraps.col(pairs.b[k]).isZero()) continue;
    pairs.shift_m[k] = box.image_shift(position_m.col(pairs.b[k]) - position_m.col(pairs.a[k]));
  }
  return true;
}

void RadiationList::order() {
  const std::size_t m = pairs.size();
  // The cell search lists a pair from whichever sphere's cell it reached it: turned to a < b, the
  // pair's flow is the same whatever the build found.
  std::int32_t spheres = 0;
  for (std::size_t k = 0; k < m; ++k) {
    if (pairs.a[k] > pairs.b[k]) {
      std::swap(pairs.a[k], pairs.b[k]);
      pairs.shift_m[k] = -pairs.shift_m[k];
    }
    spheres = std::max(spheres, pairs.b[k] + 1);
  }
  // By lower index (a counting sort), then within each lower index by (higher, shift).
  const std::vector<std::int32_t> first = run_offsets(static_cast<std::size_t>(spheres), pairs.a);
  scratch_order.resize(m);
  std::vector<std::int32_t>& sorted_pair = scratch_order;
  std::vector<std::int32_t> next(first.begin(), first.end() - 1);
  for (std::size_t k = 0; k < m; ++k)
    sorted_pair[next[pairs.a[k]]++] = static_cast<std::int32_t>(k);
  auto key = [&](std::int32_t k) {
    const Vector3& s = pairs.shift_m[k];
    return std::make_tuple(pairs.b[k], s.x(), s.y(), s.z());
  };
  for (std::int32_t s = 0; s < spheres; ++s) {
    std::sort(sorted_pair.begin() + first[s], sorted_pair.begin() + first[s + 1],
              [&](std::int32_t x, std::int32_t y) { return key(x) < key(y); });
  }
  neighbor::SpherePairs& sorted = scratch_pairs;
  sorted.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    sorted.a[k] = pairs.a[sorted_pair[k]];
    sorted.b[k] = pairs.b[sorted_pair[k]];
    sorted.shift_m[k] = pairs.shift_m[sorted_pair[k]];
  }
  std::swap(pairs, sorted);  // the old storage is the next order's scratch
}

void RadiationList::index(std::int64_t sphere_count) {
  const std::size_t m = pairs.size();
  first_of_sphere = neighbor::incidence_offsets(sphere_count, pairs);
  // Walking the pairs in order twice: first each sphere's partners below it (the pairs where it
  // is the higher index, by ascending lower index), then those above it (by ascending higher).
  its_pairs.resize(2 * m);
  std::vector<std::int32_t> next(first_of_sphere.begin(), first_of_sphere.end() - 1);
  for (std::size_t k = 0; k < m; ++k)
    its_pairs[next[pairs.b[k]]++] = 2 * static_cast<std::uint32_t>(k) + 1u;
  for (std::size_t k = 0; k < m; ++k)
    its_pairs[next[pairs.a[k]]++] = 2 * static_cast<std::uint32_t>(k);
}

bool avx2_available() {
#if defined(POWDERDEM_AVX2)
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
#else
  return false;
#endif
}

namespace {

#if defined(POWDERDEM_AVX2)
// Four pairs at a time from `begin`, lane by lane the scalar loop's operations in its order;
// returns the first pair not done.
POWDERDEM_AVX2 std::int64_t radiation_pair_heat_by_four(
    const std::int32_t* __restrict lower, const std::int32_t* __restrict higher,
    const Vector3* __restrict shift, const double* __restrict position,
    const double* __restrict fourth, const double* __restrict coefficient,
    const ShieldingTable& shielding, double inverse_d50_sq, double cutoff_sq, std::int64_t begin,
    std::int64_t end, double* __restrict heat_into_lower_w) {
  const __m256d inverse = _mm256_set1_pd(inverse_d50_sq);
  const __m256d limit = _mm256_set1_pd(cutoff_sq);
  std::int64_t k = begin;
  for (; k + 3 < end; k += 4) {
    const double* a0 = position + 3 * lower[k];
    const double* a1 = position + 3 * lower[k + 1];
    const double* a2 = position + 3 * lower[k + 2];
    const double* a3 = position + 3 * lower[k + 3];
    const double* b0 = position + 3 * higher[k];
    const double* b1 = position + 3 * higher[k + 1];
    const double* b2 = position + 3 * higher[k + 2];
    const double* b3 = position + 3 * higher[k + 3];
    const double* s = shift[k].data();  // four shifts, 12 contiguous doubles
    auto component = [&](int axis) POWDERDEM_AVX2 {
      return _mm256_sub_pd(
          _mm256_add_pd(_mm256_set_pd(b3[axis], b2[axis], b1[axis], b0[axis]),
                        _mm256_set_pd(s[9 + axis], s[6 + axis], s[3 + axis], s[axis])),
          _mm256_set_pd(a3[axis], a2[axis], a1[axis], a0[axis]));
    };
    const __m256d x = component(0);
    const __m256d y = component(1);
    const __m256d z = component(2);
    const __m256d distance_sq =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y)), _mm256_mul_pd(z, z));
    const __m256d difference =
        _mm256_sub_pd(_mm256_set_pd(fourth[higher[k + 3]], fourth[higher[k + 2]],
                                    fourth[higher[k + 1]], fourth[higher[k]]),
                      _mm256_set_pd(fourth[lower[k + 3]], fourth[lower[k + 2]],
                                    fourth[lower[k + 1]], fourth[lower[k]]));
    const __m256d into_lower =
        _mm256_mul_pd(_mm256_mul_pd(_mm256_loadu_pd(coefficient + k),
                                    shielding.of_squared_distances(distance_sq, inverse)),
                      difference);
    _mm256_storeu_pd(heat_into_lower_w + k,
                     _mm256_and_pd(_mm256_cmp_pd(distance_sq, limit, _CMP_LT_OQ), into_lower));
  }
  return k;
}
#endif

}  // namespace

void radiation_pair_heat(const RadiationList& list, const RadiationInputs& in, std::int64_t begin,
                         std::int64_t end, double* __restrict heat_into_lower_w) {
  // Plain pointers, so that the stores cannot be taken to alias the inputs and reload them.
  const std::int32_t* __restrict lower = list.pairs.a.data();
  const std::int32_t* __restrict higher = list.pairs.b.data();
  const Vector3* __restrict shift = list.pairs.shift_m.data();
  const double* __restrict position = in.sphere_position_m.data();
  const double* __restrict fourth = in.sphere_fourth_power_k4.data();
  const double* __restrict coefficient = in.pair_coefficient_w_per_k4.data();
  const ShieldingTable& shielding = in.shielding;
  const double inverse_d50_sq = 1.0 / (in.reference_diameter_m * in.reference_diameter_m);
  const double cutoff_sq = in.cutoff_m * in.cutoff_m;
  std::int64_t k = begin;
#if defined(POWDERDEM_AVX2)
  if (avx2_available()) {
    k = radiation_pair_heat_by_four(lower, higher, shift, position, fourth, coefficient, shielding,
                                    inverse_d50_sq, cutoff_sq, begin, end, heat_into_lower_w);
  }
#endif
#if defined(__SSE2__)
  // Two pairs at a time, each lane the scalar loop's operations in its order (the same bits):
  // the pass is bound by the latency of each pair's chain, and half the instructions let the
  // processor keep twice as many pairs in flight.
  const __m128d inverse = _mm_set1_pd(inverse_d50_sq);
  const __m128d limit = _mm_set1_pd(cutoff_sq);
  for (; k + 1 < end; k += 2) {
    const double* a0 = position + 3 * lower[k];
    const double* a1 = position + 3 * lower[k + 1];
    const double* b0 = position + 3 * higher[k];
    const double* b1 = position + 3 * higher[k + 1];
    const double* s0 = shift[k].data();
    const double* s1 = shift[k + 1].data();
    auto component = [&](int axis) {
      return _mm_sub_pd(_mm_add_pd(_mm_set_pd(b1[axis], b0[axis]), _mm_set_pd(s1[axis], s0[axis])),
                        _mm_set_pd(a1[axis], a0[axis]));
    };
    const __m128d x = component(0);
    const __m128d y = component(1);
    const __m128d z = component(2);
    const __m128d distance_sq =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(x, x), _mm_mul_pd(y, y)), _mm_mul_pd(z, z));
    const __m128d difference = _mm_sub_pd(_mm_set_pd(fourth[higher[k + 1]], fourth[higher[k]]),
                                          _mm_set_pd(fourth[lower[k + 1]], fourth[lower[k]]));
    const __m128d into_lower =
        _mm_mul_pd(_mm_mul_pd(_mm_loadu_pd(coefficient + k),
                              shielding.of_squared_distances(distance_sq, inverse)),
                   difference);
    _mm_storeu_pd(heat_into_lower_w + k, _mm_and_pd(_mm_cmplt_pd(distance_sq, limit), into_lower));
  }
#endif
  for (; k < end; ++k) {
    const double* pa = position + 3 * lower[k];
    const double* pb = position + 3 * higher[k];
    const Vector3 separation =
        Eigen::Map<const Vector3>(pb) + shift[k] - Eigen::Map<const Vector3>(pa);
    const double distance_sq = separation.squaredNorm();
    // Every pair is evaluated and pairs past the cut-off masked: which pairs those are is
    // unpredictable, and a branch on it cost more than the arithmetic it would skip.
    const double into_lower = coefficient[k] *
                              shielding.of_squared_distance(distance_sq, inverse_d50_sq) *
                              (fourth[higher[k]] - fourth[lower[k]]);
    heat_into_lower_w[k] = value_where_below(into_lower, distance_sq, cutoff_sq);
  }
}

}  // namespace powderdem::thermal
