#include "handlers/handlers.hpp"

#include "protocol/status.hpp"

namespace powderdem::server {

HandlerResult dispatch(RouterServices& services, const RequestContext& context,
                       v1::Request&& request) {
  switch (request.command_case()) {
    case v1::Request::kPing: return handle_ping(services, request);
    case v1::Request::kVersion: return handle_version(services, request);
    case v1::Request::kListRuns: return handle_list_runs(services, request);
    case v1::Request::kShutdown: return handle_shutdown(services, request);
    case v1::Request::kCreateRun: return handle_create_run(services, context, request);
    case v1::Request::kRestore: return handle_restore(services, context, request);
    case v1::Request::kDeleteRun: return handle_delete_run(services, context, request);
    case v1::Request::kStep:
    case v1::Request::kPause:
    case v1::Request::kResume:
    case v1::Request::kQuery:
    case v1::Request::kSetParameter:
    case v1::Request::kGetParameters:
    case v1::Request::kCheckpoint:
    case v1::Request::kConfigureStream: {
      const std::string& field = context.run_id_field;
      switch (services.registry.find(context.run_id, field).post({context, std::move(request)})) {
        case PostResult::kPosted: return std::nullopt;
        case PostResult::kClosed:
          throw_status(v1::STATUS_CODE_NOT_FOUND, field,
                       "run '" + context.run_id + "' has stopped");
        case PostResult::kFull:
          throw_status(v1::STATUS_CODE_RESOURCE_EXHAUSTED, field,
                       "run '" + context.run_id + "' has " + std::to_string(kMaxWaitingLetters) +
                           " requests or " + std::to_string(kMaxWaitingBytes >> 20) +
                           " MiB of requests waiting for it; wait for their replies");
      }
      return std::nullopt;
    }
    case v1::Request::COMMAND_NOT_SET: break;
  }
  throw_status(v1::STATUS_CODE_UNIMPLEMENTED, "command", "unknown command");
}

}  // namespace powderdem::server
