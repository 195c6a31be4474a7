#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <sstream>

#include "logging.hpp"
#include "transport/frames.hpp"
#include "transport/peer_ledger.hpp"

namespace powderdem::server {
namespace {

using Clock = std::chrono::steady_clock;
// Long enough for loopback traffic to arrive; a test waits the short one only to see nothing.
constexpr std::chrono::milliseconds kLong(2000);
constexpr std::chrono::milliseconds kShort(200);

// A socket bound on a loopback port with its ledger, the way server.cpp sets them up.
struct Watched {
  Watched(zmq::context_t& context, zmq::socket_type type, PeerLimits limits)
      : socket(context, type), log(), logger(LogLevel::kWarn, log) {
    if (type == zmq::socket_type::xpub) socket.set(zmq::sockopt::xpub_verboser, 1);
    socket.set(zmq::sockopt::sndhwm, 0);  // as server.cpp binds a TCP endpoint
    socket.set(zmq::sockopt::linger, 0);  // what is left queued is not waited for at the end
    ledger.emplace(context, socket, "test", limits, logger);
    socket.bind("tcp://127.0.0.1:*");
    endpoint = socket.get(zmq::sockopt::last_endpoint);
  }

  // Runs the owner's loop (events, what `serve` makes of each message, enforce) until `done()`
  // or `limit` passes; false when the limit passed.
  template <class Done, class Serve>
  bool serve_until(Done done, std::chrono::milliseconds limit, Serve serve) {
    const auto deadline = Clock::now() + limit;
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0},
                               {ledger->monitor().handle(), 0, ZMQ_POLLIN, 0}};
    while (Clock::now() < deadline) {
      ledger->take_events();
      for (auto frames = receive_multipart(socket); !frames.empty();
           frames = receive_multipart(socket)) {
        serve(frames);
      }
      ledger->enforce();
      if (done()) return true;
      poll_sockets(items, std::chrono::milliseconds(5));
    }
    return false;
  }

  // serve_until the log says `text`.
  template <class Serve>
  bool logs_within(std::string_view text, std::chrono::milliseconds limit, Serve serve) {
    return serve_until([&] { return log.str().find(text) != std::string::npos; }, limit, serve);
  }

  // As the publisher takes the messages an XPUB receives.
  void take_subscriptions(std::vector<zmq::message_t>& frames) {
    for (zmq::message_t& frame : frames) ledger->took_subscription(frame);
  }

  zmq::socket_t socket;
  std::ostringstream log;
  Logger logger;
  std::optional<PeerLedger> ledger;
  std::string endpoint;
};

TEST(PeerLedger, ARequestOfManyFramesPastTheLimitIsCutOff) {
  zmq::context_t context;
  Watched router(context, zmq::socket_type::router,
                 {.max_unfinished_bytes = 64 << 10, .unfinished_limit_source = "test"});
  zmq::socket_t client(context, zmq::socket_type::dealer);
  client.set(zmq::sockopt::linger, 0);
  client.connect(router.endpoint);
  // 16 MiB in 64 KiB frames, each within any per-frame limit; the owner never takes it whole.
  const std::string frame(64 << 10, 'x');
  for (int n = 0; n < 255; ++n) client.send(zmq::buffer(frame), zmq::send_flags::sndmore);
  client.send(zmq::buffer(frame));
  EXPECT_TRUE(router.logs_within("disconnected: it sent", kLong, [](auto&) {})) << router.log.str();
}

TEST(PeerLedger, WholeRequestsAreAccountedFor) {
  zmq::context_t context;
  Watched router(context, zmq::socket_type::router,
                 {.max_unfinished_bytes = 64 << 10, .unfinished_limit_source = "test"});
  zmq::socket_t client(context, zmq::socket_type::dealer);
  client.set(zmq::sockopt::linger, 0);
  client.connect(router.endpoint);
  // 16 MiB in requests of 32 KiB, far over the limit and any receive buffer (net.ipv4.tcp_rmem).
  // Each is sent once the one before was taken: the owner keeps pace, so nothing unfinished piles
  // up. (Requests sent all at once may queue in ZeroMQ faster than the owner takes them, and
  // queued whole requests count against the limit too.)
  const std::string body(32 << 10, 'x');
  int taken = 0;
  auto take = [&](std::vector<zmq::message_t>& frames) {
    router.ledger->took_request(frames);
    ++taken;
  };
  for (int n = 0; n < 512; ++n) {
    client.send(zmq::buffer(body));
    auto taken_or_cut_off = [&] { return taken > n || !router.log.str().empty(); };
    if (!router.serve_until(taken_or_cut_off, kLong, take)) break;
  }
  EXPECT_EQ(taken, 512);
  EXPECT_EQ(router.log.str(), "");
}

// The publisher's XPUB with its ledger, and a SUB for it: options set, then connect().
struct StreamAndSubscriber {
  StreamAndSubscriber(zmq::context_t& context, PeerLimits limits)
      : stream(context, zmq::socket_type::xpub, std::move(limits)),
        subscriber(context, zmq::socket_type::sub) {
    subscriber.set(zmq::sockopt::linger, 0);
  }

  void connect() { subscriber.connect(stream.endpoint); }

  // Runs the publisher's loop until the log says `text` or `limit` passes.
  bool logs_within(std::string_view text, std::chrono::milliseconds limit) {
    return stream.logs_within(text, limit, [this](std::vector<zmq::message_t>& frames) {
      stream.take_subscriptions(frames);
    });
  }

  // Subscribes to `topic` and runs the publisher's loop until the subscription has come.
  bool subscribe(const std::string& topic) {
    subscriber.set(zmq::sockopt::subscribe, topic);
    bool taken = false;
    return stream.serve_until([&] { return taken; }, kLong,
                              [&](std::vector<zmq::message_t>& frames) {
                                stream.take_subscriptions(frames);
                                taken = true;
                              });
  }

  // Charges and publishes `message` under `topic`, a prefix of it, in one frame.
  void publish(std::string_view topic, const std::string& message) {
    stream.ledger->publish(topic, message.size(), 1);
    stream.socket.send(zmq::buffer(message), zmq::send_flags::dontwait);
  }

  Watched stream;
  zmq::socket_t subscriber;
};

constexpr PeerLimits kStreamLimits{.max_unfinished_bytes = 8192,
                                   .unfinished_limit_source = "test",
                                   .max_backlog_bytes = 1 << 20,
                                   .max_subscriptions = 2};

// With two topics held (the cap of kStreamLimits), the connection stays; a third cuts it off.
void expect_two_held_and_a_third_cut_off(StreamAndSubscriber& pair) {
  EXPECT_FALSE(pair.logs_within("disconnected", kShort)) << pair.stream.log.str();
  pair.subscriber.set(zmq::sockopt::subscribe, "run/d/");
  EXPECT_TRUE(pair.logs_within("more than 2 subscriptions", kLong)) << pair.stream.log.str();
}

TEST(PeerLedger, SubscriptionsPastTheCapDisconnectAndUnsubscribingFreesRoom) {
  zmq::context_t context;
  StreamAndSubscriber pair(context, kStreamLimits);
  pair.connect();
  pair.subscriber.set(zmq::sockopt::subscribe, "run/a/");
  pair.subscriber.set(zmq::sockopt::subscribe, "run/b/");
  pair.subscriber.set(zmq::sockopt::unsubscribe, "run/a/");
  pair.subscriber.set(zmq::sockopt::subscribe, "run/c/");
  expect_two_held_and_a_third_cut_off(pair);
}

TEST(PeerLedger, ATopicSubscribedAgainIsHeldOnceAndItsLastUnsubscriptionEndsIt) {
  zmq::context_t context;
  StreamAndSubscriber pair(context, kStreamLimits);
  pair.connect();
  // Three subscriptions of one topic reach the XPUB; the SUB counts them, and sends one
  // unsubscription, with the third.
  for (int n = 0; n < 3; ++n) pair.subscriber.set(zmq::sockopt::subscribe, "run/a/");
  for (int n = 0; n < 3; ++n) pair.subscriber.set(zmq::sockopt::unsubscribe, "run/a/");
  pair.subscriber.set(zmq::sockopt::subscribe, "run/b/");
  pair.subscriber.set(zmq::sockopt::subscribe, "run/c/");
  expect_two_held_and_a_third_cut_off(pair);
}

TEST(PeerLedger, WhatZeroMqHoldsForEachQueuedFrameCountsAgainstTheBacklog) {
  zmq::context_t context;
  StreamAndSubscriber pair(context, kStreamLimits);
  pair.subscriber.set(zmq::sockopt::rcvbuf, 4096);
  pair.subscriber.set(zmq::sockopt::rcvhwm, 1);
  pair.connect();
  ASSERT_TRUE(pair.subscribe("t"));
  // 20,000 messages of 10 bytes to a subscriber that does not read: 200 kB of bytes, but with
  // the 80 bytes held beside each (one frame) 1.8 MB, over the limit of 1 MiB.
  for (int n = 0; n < 20000 && pair.stream.log.str().empty(); ++n) pair.publish("t", "t123456789");
  EXPECT_NE(pair.stream.log.str().find("bytes unread, over the limit of 1048576"),
            std::string::npos)
      << pair.stream.log.str();
}

TEST(PeerLedger, ABacklogThePeerHasReadIsForgotten) {
  zmq::context_t context;
  StreamAndSubscriber pair(context, kStreamLimits);
  pair.subscriber.set(zmq::sockopt::rcvtimeo, static_cast<int>(kLong.count()));
  pair.connect();
  ASSERT_TRUE(pair.subscribe("t"));
  // 50 rounds of 2,000 messages (180 kB a round with what is held beside them, 9 MB in all),
  // each round read whole before the next: the backlog never nears 1 MiB.
  int received = 0;
  for (int round = 0; round < 50 && pair.stream.log.str().empty(); ++round) {
    for (int n = 0; n < 2000; ++n) pair.publish("t", "t123456789");
    for (int n = 0; n < 2000; ++n) {
      zmq::message_t frame;
      if (!pair.subscriber.recv(frame)) break;
      ++received;
    }
  }
  EXPECT_EQ(received, 100000);
  EXPECT_EQ(pair.stream.log.str(), "");
}

}  // namespace
}  // namespace powderdem::server
