#pragma once
// The router thread's request handlers. Each returns the reply, or nullopt when a run worker
// answers later; a refusal is thrown (RequestError, ConfigError, ...) and turned into the error
// reply by the router's one catch.

#include <filesystem>
#include <optional>

#include "powderdem/server/server_config.hpp"
#include "powderdem/v1/service.pb.h"
#include "protocol/envelope.hpp"
#include "session/run_registry.hpp"

namespace powderdem::server {

struct RouterServices {
  const ServerConfig& config;
  std::filesystem::path data_dir;  // canonical
  RunRegistry& registry;
  bool shutdown_requested = false;
};

using HandlerResult = std::optional<v1::Reply>;

// Routes a checked request: server commands here, run commands to their run's mailbox.
HandlerResult dispatch(RouterServices& services, const RequestContext& context,
                       v1::Request&& request);

HandlerResult handle_ping(RouterServices& services, const v1::Request& request);
HandlerResult handle_version(RouterServices& services, const v1::Request& request);
HandlerResult handle_list_runs(RouterServices& services, const v1::Request& request);
HandlerResult handle_shutdown(RouterServices& services, const v1::Request& request);

HandlerResult handle_create_run(RouterServices& services, const RequestContext& context,
                                v1::Request& request);
HandlerResult handle_restore(RouterServices& services, const RequestContext& context,
                             v1::Request& request);
HandlerResult handle_delete_run(RouterServices& services, const RequestContext& context,
                                v1::Request& request);

}  // namespace powderdem::server
