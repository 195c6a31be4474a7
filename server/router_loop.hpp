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
#include "transport/peer_ledger.hpp"

namespace powderdem::server {

class Logger;

class RouterLoop {
 public:
  // `requests` is the bound ROUTER. Binds inproc://replies before any worker exists.
  RouterLoop(zmq::context_t& context, zmq::socket_t requests, PeerLedger peers,
             const ServerConfig& config, const std::filesystem::path& data_dir, Logger& logger);
  // Returns on a stop request or an accepted Shutdown, after stopping every run.
  void run(zmq::socket_t& control);
  // Once it takes no more requests; the runs may still be stopping.
  bool stopped_serving() const { return stopped_serving_.load(); }
  // Runs whose threads have not ended: still working, or stopping.
  int live_runs() const { return environment_.live_workers.load(); }

 private:
  void serve(std::vector<zmq::message_t>& frames);
  void forward_replies(int limit);
  // Sends `frames` (routing id first) unless the peer is over its backlog.
  void send_to_peer(std::vector<zmq::message_t>& frames);

  zmq::socket_t requests_;
  PeerLedger peers_;
  zmq::socket_t replies_;
  std::size_t max_message_bytes_;
  Logger& logger_;
  RunEnvironment environment_;
  RunRegistry registry_;
  RouterServices services_;
  std::atomic<bool> stopped_serving_ = false;
};

}  // namespace powderdem::server
