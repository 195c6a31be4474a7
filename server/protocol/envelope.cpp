#include "protocol/envelope.hpp"

#include <google/protobuf/descriptor.h>

#include <cstdio>

#include "logging.hpp"
#include "protocol/status.hpp"

namespace powderdem::server {

std::size_t envelope_size(std::span<const std::string_view> frames) {
  if (frames.empty()) return 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].empty()) return i + 1;
  }
  return 1;
}

v1::Request decode_request(std::span<const std::string_view> body, std::size_t max_bytes) {
  std::size_t total = 0;
  for (const std::string_view frame : body) total += frame.size();
  if (total > max_bytes) {
    throw_status(v1::STATUS_CODE_RESOURCE_EXHAUSTED, "",
                 "request of " + std::to_string(total) + " bytes exceeds the server's limit of " +
                     std::to_string(max_bytes) + " bytes (--max-message-bytes)");
  }
  if (body.size() != 1) {
    throw_invalid(
        "", "expected one frame holding a powderdem.v1.Request after the routing envelope, got " +
                std::to_string(body.size()));
  }
  // An empty frame would decode as an empty Request; say what is wrong instead.
  if (body.front().empty()) {
    throw_invalid("", "empty request frame: expected a powderdem.v1.Request");
  }
  v1::Request request;
  if (!request.ParseFromArray(body.front().data(), static_cast<int>(body.front().size()))) {
    throw_invalid("", "undecodable request: not a powderdem.v1.Request (" +
                          std::to_string(body.front().size()) + " bytes)");
  }
  return request;
}

void describe_request(const v1::Request& request, RequestContext& context) {
  context.request_id = request.request_id();
  context.client_id = request.client_id();
  if (request.command_case() == v1::Request::COMMAND_NOT_SET) return;
  const auto* reflection = request.GetReflection();
  const auto* command_field = request.GetDescriptor()->FindFieldByNumber(request.command_case());
  context.command = command_field->name();
  // Every run-scoped command has a run_id, ConfigureStream inside its settings.
  const auto& command = reflection->GetMessage(request, command_field);
  const google::protobuf::Message* holder = &command;
  std::string holder_path = context.command;
  if (const auto* settings = command.GetDescriptor()->FindFieldByName("settings")) {
    holder = &command.GetReflection()->GetMessage(command, settings);
    holder_path += ".settings";
  }
  if (const auto* run_id = holder->GetDescriptor()->FindFieldByName("run_id")) {
    context.run_id = holder->GetReflection()->GetString(*holder, run_id);
    context.run_id_field = holder_path + ".run_id";
  }
}

void check_request_header(const v1::Request& request) {
  const std::string supported =
      std::to_string(kProtocolMajor) + "." + std::to_string(kProtocolMinor);
  if (!request.has_protocol_version()) {
    throw_invalid("protocol_version", "required: this server speaks protocol " + supported);
  }
  const auto& version = request.protocol_version();
  if (version.major() != kProtocolMajor) {
    throw_status(v1::STATUS_CODE_VERSION_MISMATCH, "protocol_version.major",
                 "this server speaks protocol " + supported + ", the request " +
                     std::to_string(version.major()) + "." + std::to_string(version.minor()));
  }
  if (request.command_case() == v1::Request::COMMAND_NOT_SET) {
    throw_status(v1::STATUS_CODE_UNIMPLEMENTED, "command",
                 "no command this server knows: the request's command is empty or from a newer "
                 "protocol than " +
                     supported);
  }
}

std::string finish_reply(const RequestContext& context, v1::Reply& reply, Logger& logger) {
  if (reply.status() == v1::STATUS_CODE_UNSPECIFIED) reply.set_status(v1::STATUS_CODE_OK);
  reply.set_request_id(context.request_id);
  reply.mutable_protocol_version()->set_major(kProtocolMajor);
  reply.mutable_protocol_version()->set_minor(kProtocolMinor);

  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - context.received)
          .count();
  char duration[32];
  std::snprintf(duration, sizeof duration, "%.2f ms", elapsed_ms);
  std::string line = "request client=" + printable(context.client_id) +
                     " run=" + printable(context.run_id) + " command=" + context.command +
                     " id=" + printable(context.request_id) +
                     " status=" + std::string(status_name(reply.status())) + " " + duration;
  LogLevel level = LogLevel::kInfo;
  if (reply.status() != v1::STATUS_CODE_OK) {
    level = reply.status() == v1::STATUS_CODE_INTERNAL ? LogLevel::kError : LogLevel::kWarn;
    if (!reply.error().field_path().empty()) {
      line += " field=" + printable(reply.error().field_path(), 128);
    }
    line += " error=\"" + printable(reply.error().message(), 512) + "\"";
  }
  logger.write(level, line);
  return reply.SerializeAsString();
}

}  // namespace powderdem::server
