#include <gtest/gtest.h>

#include <vector>

#include "powderdem/server/server_config.hpp"

namespace powderdem::server {
namespace {

ServerConfig parse(std::vector<std::string_view> args) { return parse_server_arguments(args); }

TEST(ServerConfig, ParsesEveryOption) {
  const ServerConfig c =
      parse({"--bind", "tcp://127.0.0.1:*", "--pub", "ipc:///tmp/s", "--data-dir", "/d",
             "--max-runs", "2", "--max-particles", "5000", "--max-message-bytes", "1MiB",
             "--allow-shutdown", "--log-level", "debug", "--scene-dir", "/s", "--threads", "3"});
  EXPECT_EQ(c.bind_endpoint, "tcp://127.0.0.1:*");
  EXPECT_EQ(c.pub_endpoint, "ipc:///tmp/s");
  EXPECT_EQ(c.data_dir, "/d");
  EXPECT_EQ(c.max_runs, 2u);
  EXPECT_EQ(c.max_particles, 5000);
  EXPECT_EQ(c.max_message_bytes, 1u << 20);
  EXPECT_TRUE(c.allow_shutdown);
  EXPECT_EQ(c.log_level, LogLevel::kDebug);
  EXPECT_EQ(c.scene_dir, "/s");
  EXPECT_EQ(c.max_threads_per_run, 3);
  EXPECT_FALSE(c.curve_enabled());
}

TEST(ServerConfig, ParsesTheLimits) {
  const ServerConfig c =
      parse({"--max-run-memory", "2GiB", "--max-peer-backlog", "8MiB", "--max-subscriptions", "9",
             "--max-stream-frame", "1MiB", "--stop-timeout", "2.5"});
  EXPECT_EQ(c.max_run_memory_bytes, std::size_t{2} << 30);
  EXPECT_EQ(c.max_peer_backlog_bytes, std::size_t{8} << 20);
  EXPECT_EQ(c.max_subscriptions, 9u);
  EXPECT_EQ(c.max_stream_frame_bytes, std::size_t{1} << 20);
  EXPECT_EQ(c.stop_timeout_s, 2.5);
}

TEST(ServerConfig, DefaultsAreLoopbackAndBounded) {
  const ServerConfig c = parse({"--data-dir", "/d"});
  EXPECT_EQ(c.bind_endpoint, "tcp://127.0.0.1:5555");
  EXPECT_EQ(c.pub_endpoint, "tcp://127.0.0.1:5556");
  EXPECT_EQ(c.max_runs, 4u);
  EXPECT_EQ(c.max_particles, 200'000);
  EXPECT_EQ(c.max_message_bytes, 64u << 20);
  EXPECT_EQ(c.max_threads_per_run, 0);  // no cap
  EXPECT_EQ(c.max_run_memory_bytes, std::size_t{4} << 30);
  EXPECT_EQ(c.max_peer_backlog_bytes, std::size_t{128} << 20);
  EXPECT_EQ(c.max_subscriptions, 256u);
  EXPECT_EQ(c.max_stream_frame_bytes, std::size_t{16} << 20);
  EXPECT_EQ(c.stop_timeout_s, 10.0);
  EXPECT_FALSE(c.allow_shutdown);
  EXPECT_NO_THROW(validate_server_config(c));
}

TEST(ServerConfig, BadArgumentsAreUsageErrors) {
  EXPECT_THROW(parse({"--bogus"}), UsageError);
  EXPECT_THROW(parse({"--bind"}), UsageError);
  EXPECT_THROW(parse({"--max-runs", "0"}), UsageError);
  EXPECT_THROW(parse({"--max-runs", "3x"}), UsageError);
  EXPECT_THROW(parse({"--log-level", "loud"}), UsageError);
  EXPECT_THROW(parse({"--stop-timeout", "-1"}), UsageError);
  EXPECT_THROW(parse({"--stop-timeout", "1e9"}), UsageError);  // a wait that would not end
  EXPECT_THROW(parse({"--stop-timeout", "nan"}), UsageError);
  EXPECT_THROW(parse({"--max-run-memory", "0"}), UsageError);
  EXPECT_THROW(validate_server_config(parse({})), UsageError);  // no data dir
}

TEST(ServerConfig, ThreadCapIsZeroOrABoundedCount) {
  EXPECT_EQ(parse({"--threads", "0"}).max_threads_per_run, 0);
  EXPECT_EQ(parse({"--threads", "1024"}).max_threads_per_run, 1024);
  for (const std::string_view bad : {"-1", "1025", "4x", "", "99999999999999999999"}) {
    try {
      parse({"--threads", bad});
      ADD_FAILURE() << "--threads " << bad << " was accepted";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("--threads"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("1024"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parse({"--threads"}), UsageError);
}

TEST(ServerConfig, ByteSizes) {
  EXPECT_EQ(parse_byte_size("1024"), 1024u);
  EXPECT_EQ(parse_byte_size("512KiB"), 512u << 10);
  EXPECT_EQ(parse_byte_size("64MiB"), 64u << 20);
  EXPECT_EQ(parse_byte_size("2G"), std::size_t{2} << 30);
  EXPECT_THROW(parse_byte_size("0"), UsageError);
  EXPECT_THROW(parse_byte_size("12XB"), UsageError);
  EXPECT_THROW(parse_byte_size("MiB"), UsageError);
}

TEST(ServerConfig, LoopbackEndpoints) {
  EXPECT_TRUE(is_loopback_endpoint("tcp://127.0.0.1:5555"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://127.0.0.1:*"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://127.1.2.3:1"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://localhost:1"));
  EXPECT_TRUE(is_loopback_endpoint("tcp://[::1]:1"));
  EXPECT_TRUE(is_loopback_endpoint("ipc:///tmp/x"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://0.0.0.0:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://*:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://192.168.1.2:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://[::]:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://eth0:5555"));
  EXPECT_FALSE(is_loopback_endpoint("tcp://example.org:5555"));
  EXPECT_FALSE(is_loopback_endpoint("udp://127.0.0.1:5555"));
}

TEST(ServerConfig, BindTargetsZeroMqAccepts) {
  EXPECT_EQ(bind_target("tcp://localhost:5555").endpoint, "tcp://127.0.0.1:5555");
  EXPECT_FALSE(bind_target("tcp://localhost:*").ipv6);
  EXPECT_EQ(bind_target("tcp://[::1]:*").endpoint, "tcp://[::1]:*");
  EXPECT_TRUE(bind_target("tcp://[::1]:*").ipv6);
  EXPECT_FALSE(bind_target("tcp://127.0.0.1:1").ipv6);
  EXPECT_EQ(bind_target("ipc:///tmp/x").endpoint, "ipc:///tmp/x");
}

TEST(ServerConfig, WildcardsAreAdvertisedAsLoopback) {
  EXPECT_EQ(connectable_endpoint("tcp://0.0.0.0:40213"), "tcp://127.0.0.1:40213");
  EXPECT_EQ(connectable_endpoint("tcp://[::]:40213"), "tcp://[::1]:40213");
  EXPECT_EQ(connectable_endpoint("tcp://192.168.1.2:7"), "tcp://192.168.1.2:7");
  EXPECT_EQ(connectable_endpoint("tcp://127.0.0.1:7"), "tcp://127.0.0.1:7");
  EXPECT_EQ(connectable_endpoint("ipc:///tmp/x"), "ipc:///tmp/x");
}

TEST(ServerConfig, RefusesNonLoopbackWithoutCurveAndHalfCurve) {
  ServerConfig c = parse({"--data-dir", "/d", "--bind", "tcp://0.0.0.0:5555"});
  EXPECT_THROW(validate_server_config(c), UsageError);
  c.curve_secret_key_file = "s";
  EXPECT_THROW(validate_server_config(c), UsageError);
  c.curve_public_key_file = "p";
  c.curve_allowed_clients_file = "a";
  EXPECT_NO_THROW(validate_server_config(c));
}

}  // namespace
}  // namespace powderdem::server
