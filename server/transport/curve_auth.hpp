#pragma once
// CURVE encryption and authentication. Key files hold one Z85 key (40 characters), the text
// zmq_curve_keypair() / zmq.curve_keypair() produce; `powderdemd keygen` writes a pair. The
// allow-list holds one client public key per line, '#' starting a comment line. Every incoming
// CURVE handshake is checked by a ZAP handler (RFC 27) on inproc://zeromq.zap.01, on its own
// thread, that accepts exactly the listed keys and logs each refusal.

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <zmq.hpp>

namespace powderdem::server {

class Logger;

inline constexpr std::size_t kZ85KeyLength = 40;
inline constexpr const char* kZapDomain = "powderdem";

// The key a line holds: its first 40 characters when they are Z85 and end the line or precede
// whitespace (what follows is a comment). nullopt for a blank line or a '#' comment. Throws
// std::runtime_error for anything else. (Z85 has '#' among its digits, hence the order.)
std::optional<std::string> key_in_line(std::string_view line);

// The one key in a key file; std::runtime_error naming the file when it has none or several.
std::string read_key_file(const std::filesystem::path& path);
// Every key in an allow-list file (possibly none); std::runtime_error naming file and line.
std::vector<std::string> read_allow_list(const std::filesystem::path& path);

// The public key that belongs to a Z85 secret key.
std::string curve_public_key_of(const std::string& secret_z85);

// Writes PREFIX.public (0644) and PREFIX.secret (0600), refusing to overwrite either.
void write_keypair(const std::string& prefix);

// Makes `socket` a CURVE server checked by the ZAP handler. Call before binding.
void make_curve_server(zmq::socket_t& socket, const std::string& secret_z85);

class ZapHandler {
 public:
  // Binds the ZAP endpoint at once: libzmq lets every CURVE client in while no handler is bound.
  ZapHandler(zmq::context_t& context, const std::vector<std::string>& allowed_z85, Logger& logger);
  void run(zmq::socket_t& control);

 private:
  void answer(std::vector<zmq::message_t>& request);

  zmq::socket_t socket_;
  std::set<std::string> allowed_;  // 32-byte binary keys, as ZAP presents them
  Logger& logger_;
};

}  // namespace powderdem::server
