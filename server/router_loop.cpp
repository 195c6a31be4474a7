#include "router_loop.hpp"

#include <limits>

#include "logging.hpp"
#include "powderdem/parallel.hpp"
#include "protocol/envelope.hpp"
#include "protocol/status.hpp"
#include "transport/endpoints.hpp"
#include "transport/frames.hpp"

namespace powderdem::server {

namespace {

// Per wake-up, so neither direction can starve the other.
constexpr int kBatch = 64;
constexpr std::chrono::milliseconds kPeerCheckInterval(10);

}  // namespace

RouterLoop::RouterLoop(zmq::context_t& context, zmq::socket_t requests, PeerLedger peers,
                       const ServerConfig& config, const std::filesystem::path& data_dir,
                       Logger& logger)
    : requests_(std::move(requests)),
      peers_(std::move(peers)),
      replies_(context, zmq::socket_type::pull),
      max_message_bytes_(config.max_message_bytes),
      logger_(logger),
      environment_{context,
                   data_dir,
                   config.max_particles,
                   static_cast<double>(config.max_run_memory_bytes),
                   config.max_stream_frame_bytes,
                   config.writer_executable,
                   logger,
                   CoreShare(max_threads(), config.max_threads_per_run)},
      registry_(environment_, config.max_runs),
      services_{config, data_dir, registry_} {
  replies_.set(zmq::sockopt::rcvhwm, 0);
  replies_.bind(kRepliesEndpoint);
}

void RouterLoop::run(zmq::socket_t& control) {
  zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0},
                             {replies_.handle(), 0, ZMQ_POLLIN, 0},
                             {requests_.handle(), 0, ZMQ_POLLIN, 0},
                             {peers_.monitor().handle(), 0, ZMQ_POLLIN, 0}};
  while (!services_.shutdown_requested) {
    // The timeout bounds how far past its limit a request still arriving gets, and how long a
    // retired worker waits to be joined.
    poll_sockets(items, kPeerCheckInterval);
    if (items[0].revents & ZMQ_POLLIN) break;
    if (items[3].revents & ZMQ_POLLIN) peers_.take_events();
    if (items[1].revents & ZMQ_POLLIN) forward_replies(kBatch);
    for (int n = 0; n < kBatch && !services_.shutdown_requested && (items[2].revents & ZMQ_POLLIN);
         ++n) {
      std::vector<zmq::message_t> frames = receive_multipart(requests_);
      if (frames.empty()) break;
      peers_.took_request(frames);
      serve(frames);
    }
    peers_.enforce();
    registry_.reap();
  }
  stopped_serving_ = true;
  logger_.info("stopping: finishing every run");
  registry_.stop_all();
  forward_replies(std::numeric_limits<int>::max());
}

void RouterLoop::serve(std::vector<zmq::message_t>& frames) {
  std::vector<std::string_view> views;
  views.reserve(frames.size());
  for (const zmq::message_t& frame : frames) views.push_back(frame.to_string_view());
  const std::size_t envelope = envelope_size(views);
  RequestContext context;
  context.envelope.assign(views.begin(), views.begin() + static_cast<std::ptrdiff_t>(envelope));
  std::optional<v1::Reply> reply;
  try {
    v1::Request request = decode_request(std::span(views).subspan(envelope), max_message_bytes_);
    describe_request(request, context);
    check_request_header(request);
    reply = dispatch(services_, context, std::move(request));
  } catch (const std::exception& e) {
    reply = error_reply(e);
  }
  if (!reply) return;
  std::string body = finish_reply(context, *reply, logger_);
  if (!context.envelope.empty() &&
      !peers_.queue_reply(context.envelope.front(), body.size(), context.envelope.size() + 1)) {
    return;
  }
  send_reply_frames(requests_, context.envelope, std::move(body));
}

void RouterLoop::forward_replies(int limit) {
  for (int n = 0; n < limit; ++n) {
    std::vector<zmq::message_t> frames = receive_multipart(replies_);
    if (frames.empty()) return;
    send_to_peer(frames);
  }
}

void RouterLoop::send_to_peer(std::vector<zmq::message_t>& frames) {
  std::size_t bytes = 0;
  for (const zmq::message_t& frame : frames) bytes += frame.size();
  if (!peers_.queue_reply(frames.front().to_string_view(), bytes, frames.size())) return;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    // A ROUTER drops what it cannot route (the client has gone) rather than blocking.
    requests_.send(frames[f],
                   f + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

}  // namespace powderdem::server
