#pragma once
#include <cmath>

#include "powderdem/config.hpp"

namespace powderdem {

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

  // The shift to add to `b - a` so that it becomes the shortest periodic image.
  Vector3 image_shift(const Vector3& separation) const {
    Vector3 shift = Vector3::Zero();
    for (int axis = 0; axis < 2; ++axis) {
      if (periodic_[axis])
        shift[axis] = -length_[axis] * std::round(separation[axis] / length_[axis]);
    }
    return shift;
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
  Vector3 lower_ = Vector3::Zero();
  Vector3 length_ = Vector3::Ones();
  bool periodic_[3] = {false, false, false};
};

}  // namespace powderdem
