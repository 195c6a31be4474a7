#pragma once
// Assertions that report relative errors, so a failure says how far off the engine is, and the
// recording of measured values (run a test binary with --gtest_output=json to collect them).

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

namespace powderdem::test {

inline double relative_error(double actual, double expected) {
  return std::abs(actual - expected) / std::abs(expected);
}

// EXPECT_TRUE(relatively_near(actual, expected, 0.01)): |actual - expected| <= 0.01 |expected|.
inline ::testing::AssertionResult relatively_near(double actual, double expected,
                                                  double tolerance) {
  const double error = relative_error(actual, expected);
  if (error <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "actual " << actual << " vs expected " << expected
                                       << ": relative error " << error << " exceeds " << tolerance;
}

// EXPECT_TRUE(contains(error.what(), "body 3")).
inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

inline void record(const std::string& key, double value) {
  std::ostringstream text;
  text << std::setprecision(8) << value;
  ::testing::Test::RecordProperty(key, text.str());
}

}  // namespace powderdem::test
