#include "geometry/periodic_box.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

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

TEST(PeriodicBox, ItsRoundingIsStdRoundToTheBit) {
  std::vector<double> values{0.0,
                             -0.0,
                             0.5,
                             -0.5,
                             1.5,
                             -1.5,
                             2.5,
                             -2.5,
                             0.49999999999999994,
                             -0.49999999999999994,
                             1e15 + 0.5,
                             2251799813685248.5,
                             4.5e15,
                             1e300,
                             -1e300,
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()};
  std::uint64_t state = 7;
  for (int k = 0; k < 100000; ++k) {  // separations over a period, and beyond
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(state >> 11) / 9007199254740992.0;
    values.push_back((u - 0.5) * std::pow(10.0, k % 7 - 2));
    values.push_back(std::nextafter(std::round(values.back()) + 0.5, 0.0));
  }
  for (const double q : values) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(round_without_a_call(q)),
              std::bit_cast<std::uint64_t>(std::round(q)))
        << q;
  }
  EXPECT_TRUE(std::isnan(round_without_a_call(std::nan(""))));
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
