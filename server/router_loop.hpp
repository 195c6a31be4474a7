#pragma once
// The thread that owns the ROUTER socket. It decodes and checks each request, answers server
// commands itself, hands run commands to their run's mailbox and forwards the replies the
// workers send back over inproc://replies. Nothing here waits on a run.

#include <atomic>
#include <filesystem>

#include <zmq.hpp>

#include "handlers/handlers.hpp"
#include "powderdem/server/server_config.hpp"
#include "session/run_registry.hpp"

namespace powderdem::server {

class Logger;

class RouterLoop {
 public:
  // `requests` is the bound ROUTER. Binds inproc://replies before any worker exists.
  RouterLoop(zmq::context_t& context, zmq::socket_t requests, const ServerConfig& config,
             const std::filesystem::path& data_dir, Logger& logger);
  // Returns on a stop request or an accepted Shutdown, after stopping every run.
  void run(zmq::socket_t& control);
  bool finished() const { return finished_.load(); }

 private:
  void serve(std::vector<zmq::message_t>& frames);
  void forward_replies(int limit);

  zmq::socket_t requests_;
  zmq::socket_t replies_;
  std::size_t max_message_bytes_;
  Logger& logger_;
  RunEnvironment environment_;
  RunRegistry registry_;
  RouterServices services_;
  std::atomic<bool> finished_ = false;
};

}  // namespace powderdem::server
