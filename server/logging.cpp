#include "logging.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <string>

namespace powderdem::server {

namespace {

std::string timestamp() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[32];
  const std::size_t length = std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(buffer + length, sizeof buffer - length, ".%03dZ", static_cast<int>(millis));
  return buffer;
}

}  // namespace

Logger::Logger(LogLevel threshold) : Logger(threshold, std::cerr) {}

Logger::Logger(LogLevel threshold, std::ostream& out) : threshold_(threshold), out_(out) {}

void Logger::write(LogLevel level, std::string_view text) {
  if (!enabled(level)) return;
  std::string line = timestamp();
  line += ' ';
  line += log_level_name(level);
  line += ' ';
  line += text;
  line += '\n';
  const std::lock_guard lock(mutex_);
  out_ << line << std::flush;
}

std::string printable(std::string_view text, std::size_t max_length) {
  std::string out;
  for (const char c : text.substr(0, max_length)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f || c == '"' || c == '\\') {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
      out += escaped;
    } else {
      out += c;
    }
  }
  if (text.size() > max_length) out += "...";
  return out;
}

}  // namespace powderdem::server
