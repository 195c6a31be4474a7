#pragma once
// The inproc endpoints that connect the server's threads, all on the server's one context.

namespace powderdem::server {

// Run workers PUSH finished stream frames here; the publisher thread PULLs and forwards them.
inline constexpr const char* kPublisherEndpoint = "inproc://publisher";
// Run workers PUSH deferred replies (envelope + reply) here; the router thread forwards them.
inline constexpr const char* kRepliesEndpoint = "inproc://replies";

}  // namespace powderdem::server
