#include "transport/publisher.hpp"

#include <string>

#include "logging.hpp"
#include "transport/endpoints.hpp"
#include "transport/frames.hpp"

namespace powderdem::server {

Publisher::Publisher(zmq::context_t& context, zmq::socket_t stream, PeerLedger subscribers,
                     Logger& logger)
    : stream_(std::move(stream)),
      subscribers_(std::move(subscribers)),
      frames_(context, zmq::socket_type::pull),
      logger_(logger) {
  frames_.bind(kPublisherEndpoint);
}

void Publisher::run(zmq::socket_t& control) {
  zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0},
                             {frames_.handle(), 0, ZMQ_POLLIN, 0},
                             {stream_.handle(), 0, ZMQ_POLLIN, 0},
                             {subscribers_.monitor().handle(), 0, ZMQ_POLLIN, 0}};
  while (true) {
    // The timeout bounds how far past its limit a peer sending to the stream socket gets.
    poll_sockets(items, std::chrono::milliseconds(10));
    if (items[0].revents & ZMQ_POLLIN) return;
    if (items[3].revents & ZMQ_POLLIN) subscribers_.take_events();
    if (items[1].revents & ZMQ_POLLIN) forward_frames();
    if (items[2].revents & ZMQ_POLLIN) take_subscriptions();
    subscribers_.enforce();
  }
}

void Publisher::forward_frames() {
  // In batches, so that subscriptions are still read under a flood of frames.
  for (int n = 0; n < 256; ++n) {
    std::vector<zmq::message_t> frames = receive_multipart(frames_);
    if (frames.empty()) return;
    std::size_t bytes = 0;
    for (const zmq::message_t& frame : frames) bytes += frame.size();
    subscribers_.publish(frames.front().to_string_view(), bytes, frames.size());
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const bool last = f + 1 == frames.size();
      // An XPUB never blocks, and with no high-water mark (server.cpp) it drops nothing.
      stream_.send(frames[f], last ? zmq::send_flags::dontwait
                                   : zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    }
  }
}

void Publisher::take_subscriptions() {
  for (std::vector<zmq::message_t> frames = receive_multipart(stream_); !frames.empty();
       frames = receive_multipart(stream_)) {
    for (zmq::message_t& frame : frames) {
      subscribers_.took_subscription(frame);
      const std::string_view message = frame.to_string_view();
      if (message.empty() || !logger_.enabled(LogLevel::kDebug)) continue;
      const bool subscribe = message.front() == '\x01';
      logger_.debug(std::string(subscribe ? "stream subscribe" : "stream unsubscribe") +
                    " topic=\"" + printable(message.substr(1), 128) + "\"");
    }
  }
}

}  // namespace powderdem::server
