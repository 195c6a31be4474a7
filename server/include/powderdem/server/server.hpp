#pragma once
// powderdemd in a class: constructing a Server binds its sockets, writes connection.json and
// starts its threads; it then serves until stop() or an accepted Shutdown request. Tests and
// benchmarks run it in-process; main.cpp wraps it with signal handling. docs/protocol.md
// describes what it speaks.

#include <filesystem>
#include <memory>
#include <string>

#include "powderdem/server/server_config.hpp"

namespace powderdem::server {

struct ConnectionInfo {
  std::string endpoint;          // requests (ROUTER), as bound: a '*' port resolved
  std::string pub_endpoint;      // stream (XPUB)
  std::string curve_server_key;  // Z85 public key; empty without CURVE
  std::filesystem::path file;    // <data-dir>/connection.json
};

class Server {
 public:
  // Throws UsageError for a configuration that validate_server_config refuses or key files
  // that cannot be read, and std::runtime_error (zmq::error_t) when an endpoint cannot be bound.
  explicit Server(ServerConfig config);
  ~Server();  // stop() and wait(); removes connection.json
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  const ConnectionInfo& connection() const;
  // Thread-safe and returns at once; wait() then returns once every run has stopped.
  void stop();
  // Whether the server has stopped serving (after stop() or a Shutdown request); its runs may
  // still be stopping.
  bool stopped() const;
  // Returns once every run has stopped and every thread has ended.
  void wait();
  // Runs whose threads have not ended yet (thread-safe).
  int live_runs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The text of connection.json: the endpoints, pid, protocol and server versions, the data
// directory and the server's CURVE public key (null without CURVE).
std::string connection_json(const ConnectionInfo& info, long pid,
                            const std::filesystem::path& data_dir);

}  // namespace powderdem::server
