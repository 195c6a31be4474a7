#include "transport/peer_ledger.hpp"

#include <arpa/inet.h>
#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <zmq.h>

#include <cstdio>
#include <cstring>
#include <optional>

#include "logging.hpp"

namespace powderdem::server {

namespace {

struct TcpCounts {
  std::uint64_t received = 0;  // bytes received from the peer
  std::uint64_t acked = 0;     // bytes sent and acknowledged by the peer
  std::uint64_t receive_buffer = 0;
};

std::optional<TcpCounts> tcp_counts(int fd) {
  tcp_info info{};
  socklen_t length = sizeof info;
  if (getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &length) != 0) return std::nullopt;
  int buffer = 0;
  socklen_t buffer_length = sizeof buffer;
  if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, &buffer_length) != 0) return std::nullopt;
  return TcpCounts{info.tcpi_bytes_received, info.tcpi_bytes_acked,
                   static_cast<std::uint64_t>(buffer)};
}

// "127.0.0.1:40213" or "[::1]:40213"; empty for a descriptor that is not a TCP connection.
std::string peer_of(int fd) {
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return {};
  char host[INET6_ADDRSTRLEN] = {};
  char text[INET6_ADDRSTRLEN + 16] = {};
  if (address.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&address);
    inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
    std::snprintf(text, sizeof text, "%s:%u", host, unsigned{ntohs(v4->sin_port)});
    return text;
  }
  if (address.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&address);
    inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
    std::snprintf(text, sizeof text, "[%s]:%u", host, unsigned{ntohs(v6->sin6_port)});
    return text;
  }
  return {};
}

std::uint64_t unsigned_difference(std::uint64_t a, std::uint64_t b) { return a > b ? a - b : 0; }

}  // namespace

int source_descriptor(zmq::message_t& frame) { return zmq_msg_get(frame.handle(), ZMQ_SRCFD); }

PeerLedger::PeerLedger(zmq::context_t& context, zmq::socket_t& socket, std::string name,
                       PeerLimits limits, Logger& logger)
    : monitor_(context, zmq::socket_type::pair),
      name_(std::move(name)),
      limits_(limits),
      logger_(logger) {
  const std::string endpoint = "inproc://monitor/" + name_;
  if (zmq_socket_monitor(socket.handle(), endpoint.c_str(),
                         ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) != 0) {
    throw zmq::error_t();
  }
  monitor_.set(zmq::sockopt::linger, 0);
  monitor_.connect(endpoint);
}

void PeerLedger::take_events() {
  while (true) {
    zmq::message_t event;
    if (!monitor_.recv(event, zmq::recv_flags::dontwait)) return;
    // [uint16 event, uint32 value][endpoint]; the value is the connection's descriptor.
    std::uint16_t kind = 0;
    std::uint32_t value = 0;
    if (event.size() >= 6) {
      std::memcpy(&kind, event.data(), sizeof kind);
      std::memcpy(&value, static_cast<const char*>(event.data()) + 2, sizeof value);
    }
    while (event.more()) {
      zmq::message_t rest;
      (void)monitor_.recv(rest, zmq::recv_flags::none);
      event = std::move(rest);
    }
    const int fd = static_cast<int>(value);
    if (kind == ZMQ_EVENT_ACCEPTED) accepted(fd);
    if (kind == ZMQ_EVENT_DISCONNECTED) closed(fd);
  }
}

void PeerLedger::accepted(int fd) {
  std::string peer = peer_of(fd);
  if (peer.empty() || !tcp_counts(fd)) return;
  closed(fd);  // a descriptor reused before its disconnection was reported
  connections_[fd].peer = std::move(peer);
}

void PeerLedger::closed(int fd) {
  const auto it = connections_.find(fd);
  if (it == connections_.end()) return;
  std::erase_if(routing_ids_, [fd](const auto& entry) { return entry.second == fd; });
  connections_.erase(it);
}

void PeerLedger::took_message(int fd, std::string_view routing_id) {
  const auto it = connections_.find(fd);
  if (it == connections_.end()) return;
  if (const auto counts = tcp_counts(fd)) it->second.taken_bytes = counts->received;
  if (!routing_id.empty()) routing_ids_.insert_or_assign(std::string(routing_id), fd);
}

void PeerLedger::took_request(std::span<zmq::message_t> frames) {
  if (frames.empty()) return;
  took_message(source_descriptor(frames.back()), frames.front().to_string_view());
}

bool PeerLedger::queue_reply(std::string_view routing_id, std::size_t bytes, std::size_t frames) {
  const auto id = routing_ids_.find(std::string(routing_id));
  if (id == routing_ids_.end()) return true;
  const auto it = connections_.find(id->second);
  if (it == connections_.end()) return true;
  return charge(it->first, it->second, bytes, frames);
}

void PeerLedger::publish(std::string_view topic, std::size_t bytes, std::size_t frames) {
  for (auto& [fd, connection] : connections_) {
    for (const std::string& prefix : connection.subscriptions) {
      if (topic.starts_with(prefix)) {
        charge(fd, connection, bytes, frames);
        break;
      }
    }
  }
}

void PeerLedger::took_subscription(zmq::message_t& frame) {
  const int fd = source_descriptor(frame);
  took_message(fd);
  subscription(fd, frame.to_string_view());
}

void PeerLedger::subscription(int fd, std::string_view message) {
  const auto it = connections_.find(fd);
  if (it == connections_.end() || message.empty()) return;
  Connection& connection = it->second;
  const std::string topic(message.substr(1));
  if (message.front() != '\x00' && message.front() != '\x01') return;  // not a subscription
  if (message.front() == '\x00') {
    connection.subscriptions.erase(topic);
    return;
  }
  connection.subscriptions.insert(topic);
  if (limits_.max_subscriptions > 0 &&
      connection.subscriptions.size() > limits_.max_subscriptions) {
    disconnect(fd, connection,
               "it holds more than " + std::to_string(limits_.max_subscriptions) +
                   " subscriptions (--max-subscriptions)");
  }
}

bool PeerLedger::charge(int fd, Connection& connection, std::size_t bytes, std::size_t frames) {
  if (connection.disconnected) return false;
  const auto counts = tcp_counts(fd);
  if (!counts) return true;
  // What is queued beyond what the peer acknowledged: ZeroMQ's queue and the kernel's send
  // buffer. The acknowledged count also takes in ZeroMQ's framing, so the bytes err short and a
  // peer that has read everything owes nothing. The first message to an idle peer always goes,
  // however large.
  auto& in_flight = connection.in_flight;
  while (!in_flight.empty() && in_flight.front().end <= counts->acked) {
    connection.in_flight_frames -= in_flight.front().frames;
    in_flight.pop_front();
  }
  const std::uint64_t backlog = unsigned_difference(connection.queued_bytes, counts->acked) +
                                kHeldPerFrameBytes * connection.in_flight_frames;
  if (backlog > limits_.max_backlog_bytes) {
    disconnect(fd, connection,
               "it left " + std::to_string(backlog) + " bytes unread, over the limit of " +
                   std::to_string(limits_.max_backlog_bytes) + " (--max-peer-backlog)");
    return false;
  }
  connection.queued_bytes = std::max(connection.queued_bytes, counts->acked) + bytes;
  in_flight.push_back({connection.queued_bytes, frames});
  connection.in_flight_frames += frames;
  return true;
}

void PeerLedger::enforce() {
  for (auto& [fd, connection] : connections_) {
    if (connection.disconnected) continue;
    const auto counts = tcp_counts(fd);
    if (!counts) continue;
    const std::uint64_t unfinished = unsigned_difference(counts->received, connection.taken_bytes);
    if (unfinished > limits_.max_unfinished_bytes + counts->receive_buffer) {
      disconnect(fd, connection,
                 "it sent " + std::to_string(unfinished) +
                     " bytes not yet taken as whole messages, over the limit of " +
                     std::to_string(limits_.max_unfinished_bytes) + " bytes (" +
                     limits_.unfinished_limit_source + ")");
    }
  }
}

void PeerLedger::disconnect(int fd, Connection& connection, const std::string& why) {
  connection.disconnected = true;
  logger_.warn(name_ + " connection " + connection.peer + " disconnected: " + why);
  // ZeroMQ sees the connection end, drops it and frees what it held for it; the descriptor stays
  // ZeroMQ's to close.
  ::shutdown(fd, SHUT_RDWR);
}

}  // namespace powderdem::server
