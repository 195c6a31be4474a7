#pragma once
// A thread that owns sockets and polls them, stopped through an inproc PAIR: the thread polls its
// end of the pair beside its other sockets and returns when a frame arrives on it.

#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include <zmq.hpp>

namespace powderdem::server {

class ServiceThread {
 public:
  using Body = std::function<void(zmq::socket_t& control)>;

  // Binds the pair before the thread starts, so a stop request can never be lost.
  ServiceThread(zmq::context_t& context, const std::string& name, Body body);
  ~ServiceThread();  // requests a stop and joins
  ServiceThread(const ServiceThread&) = delete;
  ServiceThread& operator=(const ServiceThread&) = delete;

  // Thread-safe; harmless once the thread has returned.
  void request_stop();
  void join();

 private:
  std::mutex mutex_;
  zmq::socket_t stopper_;
  std::thread thread_;
};

}  // namespace powderdem::server
