#include "transport/curve_auth.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "logging.hpp"
#include "transport/frames.hpp"

namespace powderdem::server {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kZapEndpoint = "inproc://zeromq.zap.01";

bool is_z85_digit(char c) {
  static constexpr std::string_view kDigits =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  return kDigits.find(c) != std::string_view::npos;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string decode_key(const std::string& z85) {
  std::string binary(32, '\0');
  if (zmq_z85_decode(reinterpret_cast<std::uint8_t*>(binary.data()), z85.c_str()) == nullptr) {
    throw std::runtime_error("not a Z85 key: " + z85);
  }
  return binary;
}

std::vector<std::string> read_keys(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read: " + std::strerror(errno));
  std::vector<std::string> keys;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    try {
      if (auto key = key_in_line(line)) keys.push_back(std::move(*key));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path.string() + ":" + std::to_string(number) + ": " + e.what());
    }
  }
  return keys;
}

void write_new_file(const fs::path& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, mode);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  if (!ok) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace

std::optional<std::string> key_in_line(std::string_view line) {
  std::size_t start = 0;
  while (start < line.size() && is_space(line[start])) ++start;
  line.remove_prefix(start);
  if (line.empty()) return std::nullopt;
  std::size_t digits = 0;
  while (digits < line.size() && is_z85_digit(line[digits])) ++digits;
  if (digits == kZ85KeyLength && (line.size() == kZ85KeyLength || is_space(line[kZ85KeyLength]))) {
    return std::string(line.substr(0, kZ85KeyLength));
  }
  if (line.front() == '#') return std::nullopt;
  throw std::runtime_error("expected a 40-character Z85 key or a '#' comment");
}

std::string read_key_file(const fs::path& path) {
  const std::vector<std::string> keys = read_keys(path);
  if (keys.size() != 1) {
    throw std::runtime_error(path.string() + ": a key file holds exactly one Z85 key, this one " +
                             std::to_string(keys.size()));
  }
  decode_key(keys.front());
  return keys.front();
}

std::vector<std::string> read_allow_list(const fs::path& path) {
  std::vector<std::string> keys = read_keys(path);
  for (const std::string& key : keys) decode_key(key);
  return keys;
}

std::string curve_public_key_of(const std::string& secret_z85) {
  char public_z85[kZ85KeyLength + 1] = {};
  if (zmq_curve_public(public_z85, secret_z85.c_str()) != 0) {
    throw std::runtime_error("cannot derive the CURVE public key (libzmq without CURVE?)");
  }
  return public_z85;
}

void write_keypair(const std::string& prefix) {
  char public_z85[kZ85KeyLength + 1] = {};
  char secret_z85[kZ85KeyLength + 1] = {};
  if (zmq_curve_keypair(public_z85, secret_z85) != 0) {
    throw std::runtime_error(std::string("cannot make a CURVE key pair: ") +
                             zmq_strerror(zmq_errno()));
  }
  write_new_file(prefix + ".secret", std::string(secret_z85) + "\n", 0600);
  write_new_file(prefix + ".public", std::string(public_z85) + "\n", 0644);
}

void make_curve_server(zmq::socket_t& socket, const std::string& secret_z85) {
  socket.set(zmq::sockopt::curve_server, true);
  socket.set(zmq::sockopt::curve_secretkey, secret_z85);
  socket.set(zmq::sockopt::zap_domain, kZapDomain);
}

ZapHandler::ZapHandler(zmq::context_t& context, const std::vector<std::string>& allowed_z85,
                       Logger& logger)
    : socket_(context, zmq::socket_type::rep), logger_(logger) {
  for (const std::string& key : allowed_z85) allowed_.insert(decode_key(key));
  socket_.bind(std::string(kZapEndpoint));
}

void ZapHandler::run(zmq::socket_t& control) {
  zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0},
                             {socket_.handle(), 0, ZMQ_POLLIN, 0}};
  while (true) {
    poll_sockets(items, std::chrono::milliseconds(-1));
    if (items[0].revents & ZMQ_POLLIN) return;
    if (items[1].revents & ZMQ_POLLIN) {
      std::vector<zmq::message_t> request = receive_multipart(socket_);
      if (!request.empty()) answer(request);
    }
  }
}

// RFC 27: version, request id, domain, address, identity, mechanism, credentials...
void ZapHandler::answer(std::vector<zmq::message_t>& request) {
  std::string request_id;
  std::string status = "500";
  std::string status_text = "malformed ZAP request";
  std::string user_id;
  if (request.size() >= 6 && request[0].to_string_view() == "1.0") {
    request_id = request[1].to_string();
    const std::string address = request[3].to_string();
    const std::string mechanism = request[5].to_string();
    const bool has_key = mechanism == "CURVE" && request.size() >= 7 && request[6].size() == 32;
    if (has_key && allowed_.count(request[6].to_string()) > 0) {
      char z85[kZ85KeyLength + 1] = {};
      zmq_z85_encode(z85, request[6].data<std::uint8_t>(), 32);
      status = "200";
      status_text = "OK";
      user_id = z85;
      logger_.debug("curve accepted client key " + user_id + " from " + printable(address));
    } else {
      char z85[kZ85KeyLength + 1] = "(none)";
      if (has_key) zmq_z85_encode(z85, request[6].data<std::uint8_t>(), 32);
      status = "400";
      status_text = "client key not in the allow-list";
      logger_.warn("curve refused " + printable(mechanism) + " client key " + z85 + " from " +
                   printable(address) + ": not in --curve-allowed-clients");
    }
  }
  const std::string reply[] = {"1.0", request_id, status, status_text, user_id, ""};
  for (std::size_t f = 0; f < 6; ++f) {
    socket_.send(zmq::buffer(reply[f]),
                 f + 1 < 6 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

}  // namespace powderdem::server
