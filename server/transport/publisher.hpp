#pragma once
// The thread that owns the stream socket. Run workers push finished multipart frames to
// inproc://publisher; this thread forwards each one unchanged. The socket is an XPUB so that
// subscriptions can be logged (debug), which makes slow joiners visible when diagnosing a client.

#include <zmq.hpp>

namespace powderdem::server {

class Logger;

// Binds inproc://publisher on `context` before returning the thread body, so workers started
// afterwards can always connect. `stream` is the bound XPUB.
class Publisher {
 public:
  Publisher(zmq::context_t& context, zmq::socket_t stream, Logger& logger);
  void run(zmq::socket_t& control);

 private:
  zmq::socket_t stream_;
  zmq::socket_t frames_;
  Logger& logger_;
};

}  // namespace powderdem::server
