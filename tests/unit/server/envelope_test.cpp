#include <gtest/gtest.h>

#include <functional>
#include <sstream>
#include <vector>

#include "logging.hpp"
#include "protocol/envelope.hpp"
#include "protocol/status.hpp"

namespace powderdem::server {
namespace {

v1::StatusCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const RequestError& e) {
    return e.code();
  }
  return v1::STATUS_CODE_OK;
}

v1::Request ping_request() {
  v1::Request request;
  request.set_request_id("r1");
  request.mutable_protocol_version()->set_major(1);
  request.mutable_ping();
  return request;
}

TEST(Envelope, DealerWithoutDelimiterHasOnlyTheIdentity) {
  const std::vector<std::string_view> frames = {"id", "payload"};
  EXPECT_EQ(envelope_size(frames), 1u);
}

TEST(Envelope, ReqDelimiterBelongsToTheEnvelope) {
  const std::vector<std::string_view> frames = {"id", "", "payload"};
  EXPECT_EQ(envelope_size(frames), 2u);
  const std::vector<std::string_view> proxied = {"id1", "id2", "", "payload"};
  EXPECT_EQ(envelope_size(proxied), 3u);
}

TEST(Envelope, DecodesOneFrame) {
  const std::string bytes = ping_request().SerializeAsString();
  const std::vector<std::string_view> body = {bytes};
  const v1::Request request = decode_request(body, 1024);
  EXPECT_EQ(request.request_id(), "r1");
  EXPECT_TRUE(request.has_ping());
}

TEST(Envelope, RefusesMissingExtraEmptyAndGarbageFrames) {
  const std::string bytes = ping_request().SerializeAsString();
  auto decode = [](std::vector<std::string_view> body) {
    return [=] { decode_request(body, 1024); };
  };
  EXPECT_EQ(code_of(decode({})), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(code_of(decode({bytes, bytes})), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(code_of(decode({""})), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(code_of(decode({std::string_view("\xff\xff\xff\x07garbage", 11)})),
            v1::STATUS_CODE_INVALID_ARGUMENT);
  // Truncated: cut inside the request_id string.
  EXPECT_EQ(code_of(decode({std::string_view(bytes).substr(0, 3)})),
            v1::STATUS_CODE_INVALID_ARGUMENT);
}

TEST(Envelope, RefusesOversizedBodies) {
  const std::string bytes = ping_request().SerializeAsString();
  const std::vector<std::string_view> body = {bytes};
  EXPECT_EQ(code_of([&] { decode_request(body, bytes.size() - 1); }),
            v1::STATUS_CODE_RESOURCE_EXHAUSTED);
}

TEST(Envelope, HeaderChecks) {
  v1::Request request = ping_request();
  EXPECT_EQ(code_of([&] { check_request_header(request); }), v1::STATUS_CODE_OK);
  request.mutable_protocol_version()->set_major(2);
  EXPECT_EQ(code_of([&] { check_request_header(request); }), v1::STATUS_CODE_VERSION_MISMATCH);
  request.clear_protocol_version();
  EXPECT_EQ(code_of([&] { check_request_header(request); }), v1::STATUS_CODE_INVALID_ARGUMENT);
  request.mutable_protocol_version()->set_major(1);
  request.clear_command();
  EXPECT_EQ(code_of([&] { check_request_header(request); }), v1::STATUS_CODE_UNIMPLEMENTED);
}

TEST(Envelope, DescribesCommandAndRunId) {
  v1::Request request = ping_request();
  request.mutable_step()->set_run_id("abc");
  RequestContext context;
  describe_request(request, context);
  EXPECT_EQ(context.command, "step");
  EXPECT_EQ(context.run_id, "abc");
  EXPECT_EQ(context.run_id_field, "step.run_id");
  EXPECT_EQ(context.request_id, "r1");

  request.mutable_configure_stream()->mutable_settings()->set_run_id("xyz");
  describe_request(request, context);
  EXPECT_EQ(context.command, "configure_stream");
  EXPECT_EQ(context.run_id, "xyz");
  EXPECT_EQ(context.run_id_field, "configure_stream.settings.run_id");
}

TEST(Envelope, FinishedReplyIsStampedAndLogged) {
  std::ostringstream log;
  Logger logger(LogLevel::kInfo, log);
  RequestContext context;
  context.request_id = "r7";
  context.client_id = "tester\n";
  context.command = "ping";
  v1::Reply reply;
  reply.mutable_ping();
  v1::Reply decoded;
  ASSERT_TRUE(decoded.ParseFromString(finish_reply(context, reply, logger)));
  EXPECT_EQ(decoded.request_id(), "r7");
  EXPECT_EQ(decoded.status(), v1::STATUS_CODE_OK);
  EXPECT_EQ(decoded.protocol_version().major(), 1u);
  const std::string line = log.str();
  EXPECT_NE(line.find("command=ping"), std::string::npos);
  EXPECT_NE(line.find("status=OK"), std::string::npos);
  EXPECT_NE(line.find("client=tester\\x0a"), std::string::npos);  // one request, one line
  EXPECT_EQ(line.find('\n'), line.size() - 1);
}

TEST(Envelope, ErrorLinesCarryTheFieldAndMessage) {
  std::ostringstream log;
  Logger logger(LogLevel::kInfo, log);
  RequestContext context;
  context.command = "step";
  v1::Reply reply = error_reply(v1::STATUS_CODE_INVALID_ARGUMENT, "step.steps", "must be > 0");
  finish_reply(context, reply, logger);
  EXPECT_NE(log.str().find("warn"), std::string::npos);
  EXPECT_NE(log.str().find("field=step.steps"), std::string::npos);
  EXPECT_NE(log.str().find("must be > 0"), std::string::npos);
}

}  // namespace
}  // namespace powderdem::server
