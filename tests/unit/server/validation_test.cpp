#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>

#include <cmath>
#include <filesystem>

#include "protocol/status.hpp"
#include "protocol/validation.hpp"

namespace powderdem::server {
namespace {

namespace fs = std::filesystem;

v1::StatusCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const RequestError& e) {
    return e.code();
  }
  return v1::STATUS_CODE_OK;
}

TEST(Validation, Identifiers) {
  EXPECT_TRUE(is_identifier("run-1"));
  EXPECT_TRUE(is_identifier("Step_20"));
  EXPECT_FALSE(is_identifier(""));
  EXPECT_FALSE(is_identifier("../x"));
  EXPECT_FALSE(is_identifier("a/b"));
  EXPECT_FALSE(is_identifier("a.h5"));
  EXPECT_FALSE(is_identifier("with space"));
  EXPECT_FALSE(is_identifier(std::string(65, 'a')));
  EXPECT_TRUE(is_identifier(std::string(64, 'a')));
  try {
    require_identifier("bad/name", "checkpoint.name");
    FAIL();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.code(), v1::STATUS_CODE_INVALID_ARGUMENT);
    EXPECT_EQ(e.field_path(), "checkpoint.name");
  }
}

class PathContainment : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("powderdem-containment-" + std::to_string(::getpid()));
    fs::create_directories(root_ / "runs" / "a");
    root_ = fs::canonical(root_);
    outside_ = fs::temp_directory_path() / ("powderdem-outside-" + std::to_string(::getpid()));
    fs::create_directories(outside_);
    fs::create_directory_symlink(outside_, root_ / "escape");
  }
  void TearDown() override {
    fs::remove_all(root_);
    fs::remove_all(outside_);
  }
  fs::path root_;
  fs::path outside_;
};

TEST_F(PathContainment, InsideIsResolved) {
  EXPECT_EQ(resolve_inside(root_, "runs/a/c.h5", "p"), root_ / "runs" / "a" / "c.h5");
  EXPECT_EQ(resolve_inside(root_, (root_ / "runs/a/c.h5").string(), "p"),
            root_ / "runs" / "a" / "c.h5");
  EXPECT_EQ(resolve_inside(root_, "runs/a/../a/c.h5", "p"), root_ / "runs" / "a" / "c.h5");
  EXPECT_EQ(relative_to(root_, root_ / "runs" / "a" / "c.h5"), "runs/a/c.h5");
}

TEST_F(PathContainment, OutsideIsDenied) {
  for (const std::string path : {"../x.h5", "runs/../../x.h5", "/etc/passwd", "escape/x.h5"}) {
    EXPECT_EQ(code_of([&] { resolve_inside(root_, path, "p"); }), v1::STATUS_CODE_PERMISSION_DENIED)
        << path;
  }
  EXPECT_EQ(code_of([&] { resolve_inside(root_, "", "p"); }), v1::STATUS_CODE_INVALID_ARGUMENT);
}

TEST(Validation, ParameterValues) {
  v1::ParameterValue value;
  EXPECT_EQ(code_of([&] { to_field_value(value, "a[0].value"); }),
            v1::STATUS_CODE_INVALID_ARGUMENT);
  value.set_number(std::nan(""));
  try {
    to_field_value(value, "a[0].value");
    FAIL();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.field_path(), "a[0].value.number");
  }
  value.set_number(INFINITY);
  EXPECT_EQ(code_of([&] { to_field_value(value, "v"); }), v1::STATUS_CODE_INVALID_ARGUMENT);
  value.set_integer(7);
  EXPECT_EQ(std::get<std::int64_t>(to_field_value(value, "v")), 7);
  value.set_text("jkr");
  EXPECT_EQ(to_parameter_value(to_field_value(value, "v")).text(), "jkr");
  EXPECT_TRUE(to_parameter_value(scene::FieldValue(true)).flag());
  EXPECT_EQ(to_parameter_value(scene::FieldValue(0.5)).number(), 0.5);
}

TEST(Validation, Numbers) {
  EXPECT_EQ(require_non_negative(0.0, "x"), 0.0);
  EXPECT_EQ(code_of([] { require_non_negative(-1.0, "x"); }), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(code_of([] { require_finite(std::nan(""), "x"); }), v1::STATUS_CODE_INVALID_ARGUMENT);
}

}  // namespace
}  // namespace powderdem::server
