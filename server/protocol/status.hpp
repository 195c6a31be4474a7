#pragma once
// Status codes and errors. A handler that refuses a request throws RequestError; the router
// thread and the run workers each catch in one place and turn whatever was thrown into the
// error reply, so a bad request can never escape into the loops.

#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>

#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

class RequestError : public std::runtime_error {
 public:
  RequestError(v1::StatusCode code, std::string field_path, const std::string& message)
      : std::runtime_error(message), code_(code), field_path_(std::move(field_path)) {}
  v1::StatusCode code() const { return code_; }
  const std::string& field_path() const { return field_path_; }

 private:
  v1::StatusCode code_;
  std::string field_path_;
};

// Shorthands for the common refusals.
[[noreturn]] void throw_invalid(std::string field_path, const std::string& message);
[[noreturn]] void throw_status(v1::StatusCode code, std::string field_path,
                               const std::string& message);

// "INVALID_ARGUMENT" for STATUS_CODE_INVALID_ARGUMENT.
std::string_view status_name(v1::StatusCode code);

// The reply for an exception: RequestError keeps its code; ConfigError is INVALID_ARGUMENT with
// its field path; SimulationFailure is FAILED_PRECONDITION; std::invalid_argument is
// INVALID_ARGUMENT; anything else is INTERNAL with its message.
v1::Reply error_reply(const std::exception& error);
v1::Reply error_reply(v1::StatusCode code, std::string_view field_path, std::string_view message);

}  // namespace powderdem::server
