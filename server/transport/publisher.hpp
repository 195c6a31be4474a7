#pragma once
// The thread that owns the stream socket. Run workers push finished multipart frames to
// inproc://publisher; this thread forwards each one unchanged. The socket is an XPUB (verbose:
// every subscription and unsubscription comes up) so that subscriptions can be logged (debug),
// which makes slow joiners visible, and counted per connection, with the bytes each subscriber
// has not read yet, by a PeerLedger.

#include <zmq.hpp>

#include "transport/peer_ledger.hpp"

namespace powderdem::server {

class Logger;

// Binds inproc://publisher on `context` before returning the thread body, so workers started
// afterwards can always connect. `stream` is the bound XPUB.
class Publisher {
 public:
  Publisher(zmq::context_t& context, zmq::socket_t stream, PeerLedger subscribers, Logger& logger);
  void run(zmq::socket_t& control);

 private:
  void forward_frames();
  void take_subscriptions();

  zmq::socket_t stream_;
  PeerLedger subscribers_;
  zmq::socket_t frames_;
  Logger& logger_;
};

}  // namespace powderdem::server
