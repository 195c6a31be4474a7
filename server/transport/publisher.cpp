#include "transport/publisher.hpp"

#include <string>

#include "logging.hpp"
#include "transport/endpoints.hpp"
#include "transport/frames.hpp"

namespace powderdem::server {

Publisher::Publisher(zmq::context_t& context, zmq::socket_t stream, Logger& logger)
    : stream_(std::move(stream)), frames_(context, zmq::socket_type::pull), logger_(logger) {
  frames_.bind(kPublisherEndpoint);
}

void Publisher::run(zmq::socket_t& control) {
  zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0},
                             {frames_.handle(), 0, ZMQ_POLLIN, 0},
                             {stream_.handle(), 0, ZMQ_POLLIN, 0}};
  while (true) {
    poll_sockets(items, std::chrono::milliseconds(-1));
    if (items[0].revents & ZMQ_POLLIN) return;
    if (items[1].revents & ZMQ_POLLIN) {
      // Drain in batches so that subscriptions are still read under a flood of frames.
      for (int n = 0; n < 256; ++n) {
        std::vector<zmq::message_t> frames = receive_multipart(frames_);
        if (frames.empty()) break;
        for (std::size_t f = 0; f < frames.size(); ++f) {
          const bool last = f + 1 == frames.size();
          // An XPUB never blocks: past a subscriber's high-water mark it drops the message.
          stream_.send(frames[f], last ? zmq::send_flags::dontwait
                                       : zmq::send_flags::sndmore | zmq::send_flags::dontwait);
        }
      }
    }
    if (items[2].revents & ZMQ_POLLIN) {
      for (std::vector<zmq::message_t> frames = receive_multipart(stream_); !frames.empty();
           frames = receive_multipart(stream_)) {
        const std::string_view subscription = frames.front().to_string_view();
        if (subscription.empty() || !logger_.enabled(LogLevel::kDebug)) continue;
        const bool subscribe = subscription.front() == '\x01';
        logger_.debug(std::string(subscribe ? "stream subscribe" : "stream unsubscribe") +
                      " topic=\"" + printable(subscription.substr(1), 128) + "\"");
      }
    }
  }
}

}  // namespace powderdem::server
