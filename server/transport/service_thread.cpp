#include "transport/service_thread.hpp"

namespace powderdem::server {

ServiceThread::ServiceThread(zmq::context_t& context, const std::string& name, Body body)
    : stopper_(context, zmq::socket_type::pair) {
  const std::string endpoint = "inproc://control/" + name;
  zmq::socket_t control(context, zmq::socket_type::pair);
  control.bind(endpoint);
  stopper_.set(zmq::sockopt::linger, 0);
  stopper_.connect(endpoint);
  thread_ = std::thread(
      [control = std::move(control), body = std::move(body)]() mutable { body(control); });
}

ServiceThread::~ServiceThread() {
  request_stop();
  join();
}

void ServiceThread::request_stop() {
  const std::lock_guard lock(mutex_);
  // A thread that already returned has closed its end; the frame is simply dropped.
  (void)stopper_.send(zmq::str_buffer("stop"), zmq::send_flags::dontwait);
}

void ServiceThread::join() {
  if (thread_.joinable()) thread_.join();
}

}  // namespace powderdem::server
