#include "geometry/periodic_box.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace powderdem {
namespace {

PeriodicBox box_periodic_in_y() {
  Domain d;
  d.lower_m = Vector3(0.0, -0.25e-3, 0.0);
  d.upper_m = Vector3(1e-3, 0.5e-3, 1e-3);
  d.periodic_x = false;
  d.periodic_y = true;
  return PeriodicBox(d);
}

TEST(PeriodicBox, WrapsOnlyThePeriodicAxesIntoTheHalfOpenBox) {
  const PeriodicBox box = box_periodic_in_y();
  const double lower = -0.25e-3, upper = 0.5e-3, length = 0.75e-3;
  for (double y : {lower, upper, upper + 1e-20, lower - 1e-20, upper - 1e-12, lower - 1e-9,
                   upper + 2.3 * length, lower - 5.1 * length}) {
    Vector3 p(-1e-3, y, 2e-3);
    box.wrap(p);
    EXPECT_GE(p.y(), lower) << "y = " << y;
    EXPECT_LT(p.y(), upper) << "y = " << y;
    const double turns = (y - p.y()) / length;
    EXPECT_NEAR(turns, std::round(turns), 1e-9) << "y = " << y;
    EXPECT_EQ(p.x(), -1e-3);
    EXPECT_EQ(p.z(), 2e-3);
  }
}

TEST(PeriodicBox, ImageShiftGivesTheNearestImage) {
  const PeriodicBox box = box_periodic_in_y();
  const double length = 0.75e-3;
  EXPECT_EQ(box.image_shift(Vector3(0.9e-3, 0.3e-3, 0.9e-3)), Vector3::Zero());
  EXPECT_EQ(box.image_shift(Vector3(0.0, 0.4e-3, 0.0)), Vector3(0.0, -length, 0.0));
  EXPECT_EQ(box.image_shift(Vector3(0.0, -0.7e-3, 0.0)), Vector3(0.0, length, 0.0));
  EXPECT_EQ(box.image_shift(Vector3(0.0, 1.6e-3, 0.0)), Vector3(0.0, -2.0 * length, 0.0));
}

}  // namespace
}  // namespace powderdem
