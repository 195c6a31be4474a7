#pragma once
// One line per record on stderr, prefixed with a UTC timestamp and the level. Workers, the router
// and the publisher all write here, so a line is formatted first and written under a lock.

#include <iosfwd>
#include <mutex>
#include <string>
#include <string_view>

#include "powderdem/server/server_config.hpp"

namespace powderdem::server {

class Logger {
 public:
  explicit Logger(LogLevel threshold);
  Logger(LogLevel threshold, std::ostream& out);

  bool enabled(LogLevel level) const { return level >= threshold_; }
  void write(LogLevel level, std::string_view text);

  void debug(std::string_view text) { write(LogLevel::kDebug, text); }
  void info(std::string_view text) { write(LogLevel::kInfo, text); }
  void warn(std::string_view text) { write(LogLevel::kWarn, text); }
  void error(std::string_view text) { write(LogLevel::kError, text); }

 private:
  LogLevel threshold_;
  std::ostream& out_;
  std::mutex mutex_;
};

// Text from clients (ids, names) made safe for a log line: control characters escaped, long
// values cut, so no request can forge or flood lines.
std::string printable(std::string_view text, std::size_t max_length = 64);

}  // namespace powderdem::server
