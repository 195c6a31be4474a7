#include <cstdio>
#include <utility>

#include "powderdem/server/server.hpp"
#include "protocol/envelope.hpp"

namespace powderdem::server {

namespace {

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", static_cast<unsigned char>(c));
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

std::string connection_json(const ConnectionInfo& info, long pid,
                            const std::filesystem::path& data_dir) {
  const std::string version = std::to_string(kProtocolMajor) + "." + std::to_string(kProtocolMinor);
  const std::pair<const char*, std::string> fields[] = {
      {"endpoint", json_string(info.endpoint)},
      {"pub_endpoint", json_string(info.pub_endpoint)},
      {"pid", std::to_string(pid)},
      {"protocol_version", json_string(version)},
      {"server_version", json_string(POWDERDEM_VERSION)},
      {"data_dir", json_string(data_dir.string())},
      {"curve_server_key",
       info.curve_server_key.empty() ? "null" : json_string(info.curve_server_key)},
  };
  std::string json = "{";
  for (const auto& [name, value] : fields) {
    json += (json.size() > 1 ? ",\n  \"" : "\n  \"") + std::string(name) + "\": " + value;
  }
  return json + "\n}\n";
}

}  // namespace powderdem::server
