// powderdemd: the powderdem simulation server. Exit status: 0 after a clean stop (SIGINT,
// SIGTERM or an accepted Shutdown), 1 when it cannot run (an endpoint in use, ...), 2 for a bad
// command line or an unsafe configuration.
#include <signal.h>

#include <cstdio>
#include <ctime>
#include <exception>
#include <string_view>
#include <vector>

#include "powderdem/server/server.hpp"
#include "protocol/envelope.hpp"
#include "transport/curve_auth.hpp"

namespace {

using namespace powderdem::server;

int keygen(std::span<const std::string_view> args) {
  if (args.size() != 1) {
    std::fputs("usage: powderdemd keygen OUT_PREFIX\n", stderr);
    return 2;
  }
  const std::string prefix(args[0]);
  write_keypair(prefix);
  std::printf("wrote %s.public and %s.secret\n", prefix.c_str(), prefix.c_str());
  return 0;
}

int serve(std::span<const std::string_view> args) {
  const ServerConfig config = parse_server_arguments(args);
  // Blocked before any thread starts, so every thread inherits the mask and the signals arrive
  // only here, through sigtimedwait.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Server server(config);
  while (!server.stopped()) {
    const timespec poll_interval{0, 200'000'000};
    const int signal = sigtimedwait(&signals, nullptr, &poll_interval);
    if (signal > 0) {
      std::fprintf(stderr, "powderdemd: %s, stopping\n", signal == SIGINT ? "SIGINT" : "SIGTERM");
      server.stop();
      break;
    }
  }
  server.wait();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  for (const std::string_view arg : args) {
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (arg == "--version") {
      std::printf("powderdemd %s (protocol %u.%u)\n", POWDERDEM_VERSION, kProtocolMajor,
                  kProtocolMinor);
      return 0;
    }
  }
  try {
    if (!args.empty() && args.front() == "keygen") return keygen(std::span(args).subspan(1));
    return serve(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "powderdemd: %s\n\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "powderdemd: %s\n", e.what());
    return 1;
  }
}
