// Starts the real powderdemd on loopback ephemeral ports with a temporary data directory, drives
// it from outside (the C++ minimal client, raw frames) and stops it again.

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "powderdem/v1/service.pb.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
namespace v1 = powderdem::v1;
using namespace std::chrono_literals;

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

// The exit status of `pid`, or -1 when it has not exited within `timeout`.
int wait_for_exit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(20ms);
  }
  return -1;
}

// The value of a string field in connection.json (flat, written by powderdemd itself).
std::string json_field(const std::string& text, const std::string& name) {
  const std::string key = "\"" + name + "\": \"";
  const auto start = text.find(key);
  if (start == std::string::npos) return "";
  const auto begin = start + key.size();
  return text.substr(begin, text.find('"', begin) - begin);
}

class ServerProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/powderdemd-test-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    data_dir_ = pattern;
    pid_ = spawn({POWDERDEMD, "--bind", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                  "--data-dir", data_dir_.string(), "--log-level", "warn"});
    ASSERT_GT(pid_, 0);
    const fs::path connection = data_dir_ / "connection.json";
    for (int i = 0; i < 500 && endpoint_.empty(); ++i) {
      std::this_thread::sleep_for(20ms);
      std::ifstream in(connection);
      std::stringstream text;
      text << in.rdbuf();
      endpoint_ = json_field(text.str(), "endpoint");
    }
    ASSERT_FALSE(endpoint_.empty()) << "powderdemd wrote no connection.json";
  }

  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      if (wait_for_exit(pid_, 20s) < 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    fs::remove_all(data_dir_);
  }

  // Stops the server as a user would and returns its exit status.
  int stop() {
    kill(pid_, SIGTERM);
    const int status = wait_for_exit(pid_, 20s);
    if (status >= 0) pid_ = -1;
    return status;
  }

  fs::path data_dir_;
  std::string endpoint_;
  pid_t pid_ = -1;
};

TEST_F(ServerProcess, MinimalClientRunsASceneAndTheServerStopsCleanly) {
  const pid_t client = spawn({MINIMAL_CLIENT, endpoint_, "settle"});
  ASSERT_GT(client, 0);
  EXPECT_EQ(wait_for_exit(client, 120s), 0);
  EXPECT_TRUE(fs::is_regular_file(data_dir_ / "runs" / "run-1" / "run.h5"));
  EXPECT_EQ(stop(), 0);
  EXPECT_FALSE(fs::exists(data_dir_ / "connection.json"));
}

TEST_F(ServerProcess, MalformedRequestsAreAnsweredAndTheServerStaysUp) {
  zmq::context_t context;
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::linger, 0);
  socket.set(zmq::sockopt::rcvtimeo, 10000);
  socket.connect(endpoint_);
  auto exchange = [&](const std::vector<std::string>& frames) {
    for (std::size_t f = 0; f < frames.size(); ++f) {
      socket.send(zmq::buffer(frames[f]),
                  f + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    zmq::message_t frame;
    v1::Reply reply;
    if (socket.recv(frame)) reply.ParseFromArray(frame.data(), static_cast<int>(frame.size()));
    return reply;
  };
  v1::Request ping;
  ping.set_request_id("p");
  ping.mutable_protocol_version()->set_major(1);
  ping.mutable_ping();

  v1::Reply reply = exchange({std::string("\x0a\xff\xff\xff\x0f random bytes", 18)});
  EXPECT_EQ(reply.status(), v1::STATUS_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(reply.request_id(), "");
  EXPECT_EQ(exchange({"a", "b"}).status(), v1::STATUS_CODE_INVALID_ARGUMENT);
  v1::Request unknown = ping;
  unknown.clear_command();
  EXPECT_EQ(exchange({unknown.SerializeAsString()}).status(), v1::STATUS_CODE_UNIMPLEMENTED);
  v1::Request newer = ping;
  newer.mutable_protocol_version()->set_major(2);
  EXPECT_EQ(exchange({newer.SerializeAsString()}).status(), v1::STATUS_CODE_VERSION_MISMATCH);
  v1::Request missing = ping;
  missing.mutable_query()->set_run_id("no-such-run");
  reply = exchange({missing.SerializeAsString()});
  EXPECT_EQ(reply.status(), v1::STATUS_CODE_NOT_FOUND);
  EXPECT_EQ(reply.error().field_path(), "query.run_id");
  v1::Request shutdown = ping;
  shutdown.mutable_shutdown();
  EXPECT_EQ(exchange({shutdown.SerializeAsString()}).status(), v1::STATUS_CODE_PERMISSION_DENIED);

  reply = exchange({ping.SerializeAsString()});
  EXPECT_EQ(reply.status(), v1::STATUS_CODE_OK);
  EXPECT_EQ(reply.request_id(), "p");
  EXPECT_EQ(stop(), 0);
}

}  // namespace
