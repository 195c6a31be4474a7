#pragma once
#include <cmath>

#include "powderdem/config.hpp"

namespace powderdem {

// std::round to the bit (halves away from zero, the sign of a zero kept), inline: a build for
// the baseline x86-64 calls libm for std::round, and the cell search rounds once per candidate
// pair, where the call's register spills cost more than the rounding.
inline double round_without_a_call(double q) {
  constexpr double kShifter = 6755399441055744.0;  // 1.5 x 2^52: q + it rounds q to a whole number
  if (!(std::abs(q) < 2251799813685248.0)) return std::round(q);  // 2^51, and NaN
  const double nearest_even = (q + kShifter) - kShifter;
  const double rounded =
      std::abs(q - nearest_even) == 0.5 ? q + std::copysign(0.5, q) : nearest_even;
  return std::copysign(rounded, q);
}

// The simulation box with its periodic axes: minimum images and wrapping.
class PeriodicBox {
 public:
  PeriodicBox() = default;
  explicit PeriodicBox(const Domain& domain)
      : lower_(domain.lower_m),
        length_(domain.upper_m - domain.lower_m),
        periodic_{domain.periodic_x, domain.periodic_y, false} {}

  const Vector3& lower() const { return lower_; }
  const Vector3& length() const { return length_; }
  bool periodic(int axis) const { return periodic_[axis]; }

  // The shift to add to `b - a` so that it becomes the shortest periodic image. Built from its
  // components rather than written axis by axis: a vector stored piece by piece and then read
  // whole stalls the store-to-load forwarding, once per candidate pair of the cell search.
  Vector3 image_shift(const Vector3& separation) const {
    return Vector3(image_shift_along(0, separation.x()), image_shift_along(1, separation.y()), 0.0);
  }

  // Brings a position back into [lower, upper) along the periodic axes.
  void wrap(Eigen::Ref<Vector3> position) const {
    for (int axis = 0; axis < 2; ++axis) {
      if (!periodic_[axis]) continue;
      const double offset = position[axis] - lower_[axis];
      position[axis] -= length_[axis] * std::floor(offset / length_[axis]);
      if (position[axis] >= lower_[axis] + length_[axis]) position[axis] = lower_[axis];
    }
  }

 private:
  double image_shift_along(int axis, double separation) const {
    return periodic_[axis] ? -length_[axis] * round_without_a_call(separation / length_[axis])
                           : 0.0;
  }

  Vector3 lower_ = Vector3::Zero();
  Vector3 length_ = Vector3::Ones();
  bool periodic_[3] = {false, false, false};
};

}  // namespace powderdem
