#pragma once
// What one socket's TCP peers make the server hold, in bytes, and the disconnection of a peer
// that makes it hold too much. ZeroMQ delivers a multipart message only once every part has
// arrived, and bounds its queues in messages, not bytes; so a request of many frames, replies a
// client never reads, or frames for a subscriber that never reads would otherwise be buffered
// without limit. The kernel counts, per connection, the bytes received and the bytes the peer
// acknowledged (TCP_INFO); the ledger compares them with what the owning thread took from the
// connection and queued towards it, and shuts down (shutdown(2)) a connection past its limit,
// which makes ZeroMQ drop the connection and everything it holds for it. Connections are learnt
// from the socket's monitor; a message names its connection by ZMQ_SRCFD. Not thread-safe: it
// belongs to the thread that owns the socket. Non-TCP connections (ipc) are not tracked.

#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>

#include <zmq.hpp>

namespace powderdem::server {

class Logger;

// The descriptor of the connection a received frame came from (ZMQ_SRCFD), or -1 when it has
// none (a frame the socket made itself, an inproc peer).
int source_descriptor(zmq::message_t& frame);

struct PeerLimits {
  // Bytes received from a connection and not yet taken as a whole message (a message still
  // arriving, or several queued), beyond the kernel's receive buffer.
  std::uint64_t max_unfinished_bytes = 0;
  std::string unfinished_limit_source;  // where the figure comes from, for the log
  // What is queued towards a connection and not yet acknowledged by its peer: the bytes, and
  // what ZeroMQ holds for each frame beside them (PeerLedger::kHeldPerFrameBytes).
  std::uint64_t max_backlog_bytes = 0;
  // Subscriptions held by one connection (stream socket only; 0: not counted).
  std::size_t max_subscriptions = 0;
};

class PeerLedger {
 public:
  // Starts monitoring `socket`; call before it binds, so that no connection is missed.
  PeerLedger(zmq::context_t& context, zmq::socket_t& socket, std::string name, PeerLimits limits,
             Logger& logger);

  // To poll beside the owner's other sockets; take_events() when it is readable.
  zmq::socket_t& monitor() { return monitor_; }
  void take_events();

  // A whole message from connection `fd` (its ZMQ_SRCFD) was taken: what the connection sent
  // so far is accounted for. `routing_id` (a ROUTER's first frame) names the connection for
  // replies.
  void took_message(int fd, std::string_view routing_id = {});
  // A whole request [routing id][frames...] taken from a ROUTER socket. Its connection is that
  // of the last frame: the routing-id frame the socket prepends carries no descriptor when a
  // poll fetched the message ahead.
  void took_request(std::span<zmq::message_t> frames);
  // A message of `bytes` in `frames` is about to be queued towards the connection of
  // `routing_id`. False when the peer is over its backlog: it is disconnected, and the message
  // should be dropped.
  bool queue_reply(std::string_view routing_id, std::size_t bytes, std::size_t frames);
  // A stream message of `bytes` in `frames` under `topic` is about to be published; every
  // subscriber it reaches is charged, and disconnected when over its backlog.
  void publish(std::string_view topic, std::size_t bytes, std::size_t frames);

  // The ledger is exact only where the socket queues every message it is given: the owner sets
  // ZMQ_SNDHWM to 0 (no limit), so that the backlog limit is the only one and nothing charged is
  // dropped unseen. Beside its bytes, ZeroMQ holds a message handle (zmq_msg_t) for each queued
  // frame, and the ledger a record for each message.
  static constexpr std::uint64_t kHeldPerFrameBytes = 64 + 16;
  // A message an XPUB received (a subscription: "\x01topic" or "\x00topic") taken whole from
  // its connection.
  void took_subscription(zmq::message_t& frame);
  // Disconnects every connection with more unfinished bytes than allowed; call often (the
  // owner's poll timeout bounds how far past the limit a fast sender gets). Backlogs are checked
  // as bytes are queued.
  void enforce();

 private:
  struct Connection {
    std::string peer;  // "address:port", for the log and to tell a reused descriptor apart
    std::uint64_t taken_bytes = 0;
    std::uint64_t queued_bytes = 0;  // all ever queued, in the units of TCP's acknowledged count
    // The messages queued and not yet acknowledged whole: where each ends in queued_bytes, and
    // its frames.
    struct InFlight {
      std::uint64_t end = 0;
      std::uint64_t frames = 0;
    };
    std::deque<InFlight> in_flight;
    std::uint64_t in_flight_frames = 0;
    // As the XPUB holds them for the connection: a topic subscribed again is held once, and one
    // unsubscription ends it (a SUB counts its own and sends the unsubscription with the last).
    std::set<std::string> subscriptions;
    bool disconnected = false;
  };

  void accepted(int fd);
  void closed(int fd);
  void subscription(int fd, std::string_view message);
  bool charge(int fd, Connection& connection, std::size_t bytes, std::size_t frames);
  void disconnect(int fd, Connection& connection, const std::string& why);

  zmq::socket_t monitor_;
  std::string name_;
  PeerLimits limits_;
  Logger& logger_;
  std::map<int, Connection> connections_;
  std::unordered_map<std::string, int> routing_ids_;
};

}  // namespace powderdem::server
