#include <gtest/gtest.h>

#include "powderdem/errors.hpp"
#include "protocol/status.hpp"

namespace powderdem::server {
namespace {

TEST(Status, NamesDropThePrefix) {
  EXPECT_EQ(status_name(v1::STATUS_CODE_NOT_FOUND), "NOT_FOUND");
  EXPECT_EQ(status_name(v1::STATUS_CODE_OK), "OK");
}

TEST(Status, RequestErrorKeepsItsCodeAndField) {
  const v1::Reply reply = error_reply(
      RequestError(v1::STATUS_CODE_PERMISSION_DENIED, "restore.checkpoint_path", "outside"));
  EXPECT_EQ(reply.status(), v1::STATUS_CODE_PERMISSION_DENIED);
  EXPECT_EQ(reply.error().field_path(), "restore.checkpoint_path");
  EXPECT_EQ(reply.error().message(), "outside");
}

TEST(Status, ConfigErrorIsInvalidArgumentWithItsPath) {
  const v1::Reply reply =
      error_reply(ConfigError("materials[0].poisson_ratio", "must be in [0, 0.5)"));
  EXPECT_EQ(reply.status(), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(reply.error().field_path(), "materials[0].poisson_ratio");
}

TEST(Status, OtherExceptions) {
  EXPECT_EQ(error_reply(SimulationFailure("overlap", 3, 1e-3)).status(),
            v1::STATUS_CODE_FAILED_PRECONDITION);
  EXPECT_EQ(error_reply(std::invalid_argument("bad")).status(), v1::STATUS_CODE_INVALID_ARGUMENT);
  const v1::Reply internal = error_reply(std::runtime_error("disk full"));
  EXPECT_EQ(internal.status(), v1::STATUS_CODE_INTERNAL);
  EXPECT_EQ(internal.error().message(), "disk full");
}

}  // namespace
}  // namespace powderdem::server
