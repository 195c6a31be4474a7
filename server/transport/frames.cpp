#include "transport/frames.hpp"

#include <cerrno>

namespace powderdem::server {

namespace {

// Hands the string's buffer to ZeroMQ instead of copying it: replies with particle data run to
// tens of megabytes.
zmq::message_t to_message(std::string&& text) {
  auto* owned = new std::string(std::move(text));
  return zmq::message_t(
      owned->data(), owned->size(),
      [](void*, void* hint) { delete static_cast<std::string*>(hint); }, owned);
}

}  // namespace

void send_reply_frames(zmq::socket_t& socket, std::span<const std::string> envelope,
                       std::string body) {
  for (const std::string& frame : envelope) {
    socket.send(zmq::buffer(frame), zmq::send_flags::sndmore);
  }
  socket.send(to_message(std::move(body)), zmq::send_flags::none);
}

bool send_stream_message(zmq::socket_t& socket, StreamMessage message) {
  // The first frame of a multipart message decides: once it is queued, the rest are too.
  const bool last_is_header = message.payloads.empty();
  if (!socket.send(to_message(std::move(message.topic)),
                   zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
    return false;
  }
  socket.send(to_message(std::move(message.header)),
              last_is_header ? zmq::send_flags::none : zmq::send_flags::sndmore);
  for (std::size_t p = 0; p < message.payloads.size(); ++p) {
    const bool last = p + 1 == message.payloads.size();
    socket.send(to_message(std::move(message.payloads[p])),
                last ? zmq::send_flags::none : zmq::send_flags::sndmore);
  }
  return true;
}

void poll_sockets(std::span<zmq::pollitem_t> items, std::chrono::milliseconds timeout) {
  try {
    zmq::poll(items.data(), items.size(), timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;
    for (zmq::pollitem_t& item : items) item.revents = 0;
  }
}

std::vector<zmq::message_t> receive_multipart(zmq::socket_t& socket) {
  std::vector<zmq::message_t> frames;
  zmq::message_t frame;
  if (!socket.recv(frame, zmq::recv_flags::dontwait)) return frames;
  frames.push_back(std::move(frame));
  while (frames.back().more()) {
    zmq::message_t next;
    (void)socket.recv(next, zmq::recv_flags::none);
    frames.push_back(std::move(next));
  }
  return frames;
}

}  // namespace powderdem::server
