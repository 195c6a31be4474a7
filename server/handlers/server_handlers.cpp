// Commands about the server itself, answered on the router thread.
#include <chrono>

#include "handlers/handlers.hpp"
#include "protocol/status.hpp"

#ifndef POWDERDEM_VERSION
#error "POWDERDEM_VERSION must be defined by the build"
#endif

namespace powderdem::server {

HandlerResult handle_ping(RouterServices&, const v1::Request&) {
  v1::Reply reply;
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  reply.mutable_ping()->set_server_time_s(std::chrono::duration<double>(now).count());
  return reply;
}

HandlerResult handle_version(RouterServices&, const v1::Request&) {
  v1::Reply reply;
  reply.mutable_version()->set_server_version(POWDERDEM_VERSION);
  reply.mutable_version()->mutable_protocol_version()->set_major(kProtocolMajor);
  reply.mutable_version()->mutable_protocol_version()->set_minor(kProtocolMinor);
  return reply;
}

HandlerResult handle_list_runs(RouterServices& services, const v1::Request&) {
  v1::Reply reply;
  services.registry.reap();
  // Set even when there are no runs: an empty list is still this command's result.
  v1::ListRunsReply& runs = *reply.mutable_list_runs();
  for (v1::RunInfo& info : services.registry.list()) *runs.add_runs() = std::move(info);
  return reply;
}

HandlerResult handle_shutdown(RouterServices& services, const v1::Request&) {
  if (!services.config.allow_shutdown) {
    throw_status(v1::STATUS_CODE_PERMISSION_DENIED, "shutdown",
                 "this server does not take Shutdown requests (start it with --allow-shutdown)");
  }
  // The router replies, then stops the runs (their files are finished) and returns.
  services.shutdown_requested = true;
  v1::Reply reply;
  reply.mutable_shutdown();
  return reply;
}

}  // namespace powderdem::server
