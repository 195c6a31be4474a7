#pragma once
// Sending multipart messages built from strings: replies (envelope + body) and stream frames.

#include <chrono>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <zmq.hpp>

namespace powderdem::server {

// Built by a run (session/stream.hpp); sent here as one multipart message.
struct StreamMessage {
  std::string topic;
  std::string header;  // serialized FrameHeader
  std::vector<std::string> payloads;
};

// The envelope frames, then `body`. Blocks only as the socket's high-water mark makes it.
void send_reply_frames(zmq::socket_t& socket, std::span<const std::string> envelope,
                       std::string body);

// [topic][header][payloads...]; false when the socket would block (the frame is dropped, which
// subscribers see as a gap in seq).
bool send_stream_message(zmq::socket_t& socket, StreamMessage message);

// zmq::poll that treats an interrupted wait (EINTR) as a timeout instead of throwing.
void poll_sockets(std::span<zmq::pollitem_t> items, std::chrono::milliseconds timeout);

// Every frame of the next message; empty when none is waiting.
std::vector<zmq::message_t> receive_multipart(zmq::socket_t& socket);

}  // namespace powderdem::server
