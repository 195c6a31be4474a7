#include "protocol/status.hpp"

#include "powderdem/errors.hpp"
#include "powderdem/io/files.hpp"

namespace powderdem::server {

void throw_invalid(std::string field_path, const std::string& message) {
  throw RequestError(v1::STATUS_CODE_INVALID_ARGUMENT, std::move(field_path), message);
}

void throw_status(v1::StatusCode code, std::string field_path, const std::string& message) {
  throw RequestError(code, std::move(field_path), message);
}

std::string_view status_name(v1::StatusCode code) {
  constexpr std::string_view kPrefix = "STATUS_CODE_";
  const std::string& name = v1::StatusCode_Name(code);
  if (name.empty()) return "UNKNOWN";
  return std::string_view(name).substr(name.starts_with(kPrefix) ? kPrefix.size() : 0);
}

v1::Reply error_reply(v1::StatusCode code, std::string_view field_path, std::string_view message) {
  v1::Reply reply;
  reply.set_status(code);
  reply.mutable_error()->set_message(std::string(message));
  reply.mutable_error()->set_field_path(std::string(field_path));
  return reply;
}

v1::Reply error_reply(const std::exception& error) {
  if (const auto* e = dynamic_cast<const RequestError*>(&error)) {
    return error_reply(e->code(), e->field_path(), e->what());
  }
  if (const auto* e = dynamic_cast<const ConfigError*>(&error)) {
    return error_reply(v1::STATUS_CODE_INVALID_ARGUMENT, e->field_path(), e->what());
  }
  if (dynamic_cast<const SimulationFailure*>(&error) != nullptr) {
    return error_reply(v1::STATUS_CODE_FAILED_PRECONDITION, "", error.what());
  }
  // A link planted in the data directory: the server refuses to write through it.
  if (dynamic_cast<const io::LinkRefused*>(&error) != nullptr) {
    return error_reply(v1::STATUS_CODE_FAILED_PRECONDITION, "", error.what());
  }
  if (dynamic_cast<const io::NoSpace*>(&error) != nullptr) {
    return error_reply(v1::STATUS_CODE_RESOURCE_EXHAUSTED, "", error.what());
  }
  if (dynamic_cast<const std::invalid_argument*>(&error) != nullptr) {
    return error_reply(v1::STATUS_CODE_INVALID_ARGUMENT, "", error.what());
  }
  return error_reply(v1::STATUS_CODE_INTERNAL, "", error.what());
}

}  // namespace powderdem::server
