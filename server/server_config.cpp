#include "powderdem/server/server_config.hpp"

#include <arpa/inet.h>

#include <charconv>
#include <cstdio>
#include <limits>
#include <optional>

#include "powderdem/parallel.hpp"

namespace powderdem::server {

const char* const kUsage =
    "usage:\n"
    "  powderdemd --data-dir DIR [--bind ENDPOINT] [--pub ENDPOINT] [--max-runs N]\n"
    "             [--max-particles N] [--max-message-bytes SIZE] [--max-run-memory SIZE]\n"
    "             [--max-peer-backlog SIZE] [--max-subscriptions N] [--max-stream-frame SIZE]\n"
    "             [--stop-timeout SECONDS] [--allow-shutdown]\n"
    "             [--curve-secret-key FILE --curve-public-key FILE --curve-allowed-clients FILE]\n"
    "             [--log-level debug|info|warn|error] [--scene-dir DIR] [--threads N]\n"
    "  powderdemd keygen OUT_PREFIX     writes OUT_PREFIX.public and OUT_PREFIX.secret (Z85)\n"
    "  powderdemd --version | --help\n"
    "defaults: --bind tcp://127.0.0.1:5555 --pub tcp://127.0.0.1:5556 --max-runs 4\n"
    "          --max-particles 200000 --max-message-bytes 64MiB --max-run-memory 4GiB\n"
    "          --max-peer-backlog 128MiB --max-subscriptions 256 --max-stream-frame 16MiB\n"
    "          --stop-timeout 10; port '*' picks a free port.\n"
    "Each stepping run gets an even share of the cores (OMP_NUM_THREADS, else all), at least\n"
    "one thread; --threads N caps it at N threads per run (0, the default: no cap).\n"
    "The endpoints actually bound are written to DIR/connection.json. Binding beyond loopback\n"
    "needs the three --curve-* files. docs/protocol.md describes the protocol.\n";

std::string_view log_level_name(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kError: return "error";
  }
  return "info";
}

namespace {

LogLevel parse_log_level(std::string_view text) {
  for (const LogLevel level :
       {LogLevel::kDebug, LogLevel::kInfo, LogLevel::kWarn, LogLevel::kError}) {
    if (text == log_level_name(level)) return level;
  }
  throw UsageError("--log-level takes debug, info, warn or error, not '" + std::string(text) + "'");
}

// The whole of `text` as an integer, or nullopt.
std::optional<std::int64_t> parse_integer(std::string_view text) {
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::int64_t parse_positive(std::string_view option, std::string_view text) {
  const std::optional<std::int64_t> value = parse_integer(text);
  if (!value || *value <= 0) {
    throw UsageError(std::string(option) + " takes a positive integer, not '" + std::string(text) +
                     "'");
  }
  return *value;
}

// 0 to a day, so that the wait it sets always ends.
double parse_seconds(std::string_view option, std::string_view text) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !(value >= 0.0) ||
      value > 86400.0) {
    throw UsageError(std::string(option) + " takes seconds from 0 to 86400, not '" +
                     std::string(text) + "'");
  }
  return value;
}

int parse_thread_cap(std::string_view option, std::string_view text) {
  const std::optional<std::int64_t> value = parse_integer(text);
  if (!value || *value < 0 || *value > kMaxThreads) {
    throw UsageError(std::string(option) + " takes 0 (no cap) or a thread count up to " +
                     std::to_string(kMaxThreads) + ", not '" + std::string(text) + "'");
  }
  return static_cast<int>(*value);
}

}  // namespace

std::size_t parse_byte_size(std::string_view text) {
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  const std::string_view suffix(end, static_cast<std::size_t>(text.data() + text.size() - end));
  int shift = -1;
  if (suffix.empty() || suffix == "B") shift = 0;
  if (suffix == "KiB" || suffix == "K") shift = 10;
  if (suffix == "MiB" || suffix == "M") shift = 20;
  if (suffix == "GiB" || suffix == "G") shift = 30;
  if (error != std::errc() || end == text.data() || shift < 0 || value == 0 ||
      value > (std::numeric_limits<std::uint64_t>::max() >> 31)) {
    throw UsageError(
        "a size is a positive number of bytes with an optional KiB, MiB or GiB, not '" +
        std::string(text) + "'");
  }
  return static_cast<std::size_t>(value << shift);
}

std::string describe_bytes(double bytes) {
  constexpr const char* kUnits[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double scaled = bytes;
  int unit = 0;
  while (scaled >= 1024.0 && unit < 6) {
    scaled /= 1024.0;
    ++unit;
  }
  char text[96];
  if (unit == 0) {
    std::snprintf(text, sizeof text, "%.0f bytes", bytes);
  } else {
    std::snprintf(text, sizeof text, "%.3g %s (%.0f bytes)", scaled, kUnits[unit], bytes);
  }
  return text;
}

ServerConfig parse_server_arguments(std::span<const std::string_view> args) {
  ServerConfig config;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view option = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) throw UsageError(std::string(option) + " needs a value");
      return args[++i];
    };
    if (option == "--bind") {
      config.bind_endpoint = value();
    } else if (option == "--pub") {
      config.pub_endpoint = value();
    } else if (option == "--data-dir") {
      config.data_dir = value();
    } else if (option == "--max-runs") {
      config.max_runs = static_cast<std::size_t>(parse_positive(option, value()));
    } else if (option == "--max-particles") {
      config.max_particles = parse_positive(option, value());
    } else if (option == "--max-message-bytes") {
      config.max_message_bytes = parse_byte_size(value());
    } else if (option == "--max-run-memory") {
      config.max_run_memory_bytes = parse_byte_size(value());
    } else if (option == "--max-peer-backlog") {
      config.max_peer_backlog_bytes = parse_byte_size(value());
    } else if (option == "--max-subscriptions") {
      config.max_subscriptions = static_cast<std::size_t>(parse_positive(option, value()));
    } else if (option == "--max-stream-frame") {
      config.max_stream_frame_bytes = parse_byte_size(value());
    } else if (option == "--stop-timeout") {
      config.stop_timeout_s = parse_seconds(option, value());
    } else if (option == "--allow-shutdown") {
      config.allow_shutdown = true;
    } else if (option == "--curve-secret-key") {
      config.curve_secret_key_file = value();
    } else if (option == "--curve-public-key") {
      config.curve_public_key_file = value();
    } else if (option == "--curve-allowed-clients") {
      config.curve_allowed_clients_file = value();
    } else if (option == "--log-level") {
      config.log_level = parse_log_level(value());
    } else if (option == "--scene-dir") {
      config.scene_dir = value();
    } else if (option == "--threads") {
      config.max_threads_per_run = parse_thread_cap(option, value());
    } else {
      throw UsageError("unexpected argument '" + std::string(option) + "'");
    }
  }
  return config;
}

void validate_server_config(const ServerConfig& config) {
  if (config.data_dir.empty()) throw UsageError("--data-dir DIR is required");
  const int curve_files = !config.curve_secret_key_file.empty() +
                          !config.curve_public_key_file.empty() +
                          !config.curve_allowed_clients_file.empty();
  if (curve_files != 0 && curve_files != 3) {
    throw UsageError(
        "CURVE needs all of --curve-secret-key, --curve-public-key and --curve-allowed-clients");
  }
  if (config.curve_enabled()) return;
  for (const std::string& endpoint : {config.bind_endpoint, config.pub_endpoint}) {
    if (!is_loopback_endpoint(endpoint)) {
      throw UsageError("refusing to bind " + endpoint +
                       " without CURVE: it is reachable beyond this machine, and anyone who can "
                       "connect could drive runs and write into the data directory. Bind "
                       "127.0.0.1, or give --curve-secret-key, --curve-public-key and "
                       "--curve-allowed-clients (keys from `powderdemd keygen`)");
    }
  }
}

namespace {

constexpr std::string_view kTcp = "tcp://";

// A tcp endpoint's host (brackets of an IPv6 address removed) and ":port"; nullopt for others.
struct TcpAddress {
  std::string host;
  bool bracketed = false;
  std::string_view port;  // from the ':' on
};
std::optional<TcpAddress> tcp_address(std::string_view endpoint) {
  if (!endpoint.starts_with(kTcp)) return std::nullopt;
  const std::string_view address = endpoint.substr(kTcp.size());
  const auto colon = address.rfind(':');
  if (colon == std::string_view::npos) return std::nullopt;
  TcpAddress parsed{std::string(address.substr(0, colon)), false, address.substr(colon)};
  if (parsed.host.size() >= 2 && parsed.host.front() == '[' && parsed.host.back() == ']') {
    parsed.host = parsed.host.substr(1, parsed.host.size() - 2);
    parsed.bracketed = true;
  }
  return parsed;
}

std::string tcp_endpoint(const std::string& host, bool bracketed, std::string_view port) {
  return std::string(kTcp) + (bracketed ? "[" + host + "]" : host) + std::string(port);
}

}  // namespace

BindTarget bind_target(std::string_view endpoint) {
  const std::optional<TcpAddress> address = tcp_address(endpoint);
  if (!address) return {std::string(endpoint), false};
  if (address->host == "localhost") return {tcp_endpoint("127.0.0.1", false, address->port), false};
  return {std::string(endpoint), address->bracketed};
}

std::string connectable_endpoint(std::string_view bound) {
  const std::optional<TcpAddress> address = tcp_address(bound);
  if (address && (address->host == "0.0.0.0" || address->host == "*")) {
    return tcp_endpoint("127.0.0.1", false, address->port);
  }
  if (address && address->host == "::") return tcp_endpoint("::1", true, address->port);
  return std::string(bound);
}

bool is_loopback_endpoint(std::string_view endpoint) {
  if (endpoint.starts_with("ipc://") || endpoint.starts_with("inproc://")) return true;
  const std::optional<TcpAddress> address = tcp_address(endpoint);
  if (!address) return false;
  const std::string& host = address->host;
  if (host == "localhost" || host == "lo") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  return inet_pton(AF_INET6, host.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

}  // namespace powderdem::server
