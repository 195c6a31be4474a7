#pragma once
// The commands a run's worker answers between steps.

#include <optional>

#include "powderdem/v1/service.pb.h"
#include "protocol/envelope.hpp"
#include "session/run_session.hpp"

namespace powderdem::server {

// The reply, or nullopt for a Step that waits for its target. Throws to refuse.
std::optional<v1::Reply> handle_run_request(RunSession& session, const RequestContext& context,
                                            const v1::Request& request);

}  // namespace powderdem::server
