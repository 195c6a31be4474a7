// What the server costs, measured through its sockets against an in-process Server on loopback:
//   1. the round trip of Ping;
//   2. the round trip of a Query for the 64 x 16 temperature field of a 20,000-particle run;
//   3. the stepping rate of that run while a second client queries the field at 10 Hz, over the
//      rate with nobody querying (the steps lost to serving the queries).
// Prints medians (and a 90th percentile for the latencies); asserts nothing.
//
//   bench_server [REPEATS]     default 3 queried stepping measurements

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "powderdem/server/server.hpp"
#include "powderdem/v1/service.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = powderdem::v1;
using Clock = std::chrono::steady_clock;

constexpr const char* kRunId = "bench";
constexpr int kPingCount = 2000;
constexpr int kQueryCount = 200;
constexpr double kSteppingSeconds = 3.0;
constexpr auto kQueryPeriod = std::chrono::milliseconds(100);

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double percentile(std::vector<double> values, double fraction) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1))];
}

class Client {
 public:
  Client(zmq::context_t& context, const std::string& endpoint)
      : socket_(context, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(endpoint);
  }

  v1::Reply call(v1::Request request) {
    request.set_request_id(std::to_string(++last_id_));
    request.set_client_id("bench_server");
    request.mutable_protocol_version()->set_major(1);
    socket_.send(zmq::buffer(request.SerializeAsString()), zmq::send_flags::none);
    zmq::message_t frame;
    (void)socket_.recv(frame);
    v1::Reply reply;
    if (!reply.ParseFromArray(frame.data(), static_cast<int>(frame.size())) ||
        reply.status() != v1::STATUS_CODE_OK) {
      throw std::runtime_error("request failed: " + reply.error().message());
    }
    return reply;
  }

 private:
  zmq::socket_t socket_;
  int last_id_ = 0;
};

v1::Request temperature_query() {
  v1::Request request;
  request.mutable_query()->set_run_id(kRunId);
  request.mutable_query()->mutable_temperature_grid()->set_nx(64);
  request.mutable_query()->mutable_temperature_grid()->set_nz(16);
  return request;
}

v1::Request step_request(std::int64_t steps) {
  v1::Request request;
  request.mutable_step()->set_run_id(kRunId);
  request.mutable_step()->set_steps(steps);
  request.mutable_step()->set_wait(true);
  return request;
}

v1::Request create_request() {
  v1::Request request;
  v1::CreateRunRequest& create = *request.mutable_create_run();
  create.set_run_id(kRunId);
  create.set_bundled_scene("bench-settle-20k");
  // Long enough for every measurement, and without gravity, so that the bed does not settle
  // while it is measured: the cost of a step stays the same from one measurement to the next.
  for (const char* path : {"end_time_s", "gravity_m_per_s2.z"}) {
    v1::ParameterAssignment* assignment = create.add_overrides();
    assignment->set_path(path);
    assignment->mutable_value()->set_number(path == std::string_view("end_time_s") ? 1.0 : 0.0);
  }
  return request;
}

std::vector<double> round_trips_us(Client& client, const v1::Request& request, int count) {
  std::vector<double> times;
  for (int i = 0; i < count / 10; ++i) client.call(request);  // warm up
  for (int i = 0; i < count; ++i) {
    const auto start = Clock::now();
    client.call(request);
    times.push_back(seconds_since(start) * 1e6);
  }
  return times;
}

double steps_per_second(Client& client, std::int64_t steps) {
  const auto start = Clock::now();
  client.call(step_request(steps));
  return static_cast<double>(steps) / seconds_since(start);
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const fs::path data_dir =
      fs::temp_directory_path() / ("powderdem-bench-server-" + std::to_string(::getpid()));
  try {
    powderdem::server::ServerConfig config;
    config.bind_endpoint = "tcp://127.0.0.1:*";
    config.pub_endpoint = "tcp://127.0.0.1:*";
    config.data_dir = data_dir;
    config.scene_dir = POWDERDEM_SCENES_DIR;
    config.log_level = powderdem::server::LogLevel::kWarn;
    powderdem::server::Server server(config);
    zmq::context_t context;
    Client client(context, server.connection().endpoint);

    v1::Request ping;
    ping.mutable_ping();
    const std::vector<double> pings = round_trips_us(client, ping, kPingCount);
    std::printf("ping round trip:               median %8.1f us   p90 %8.1f us   (%d calls)\n",
                percentile(pings, 0.5), percentile(pings, 0.9), kPingCount);

    const auto create_start = Clock::now();
    const v1::RunInfo run = client.call(create_request()).run();
    std::printf("run: scene %s, %lld bodies, dt %.3g s (created in %.1f s)\n",
                run.scene_name().c_str(), static_cast<long long>(run.body_count()), run.dt_s(),
                seconds_since(create_start));

    const std::vector<double> queries = round_trips_us(client, temperature_query(), kQueryCount);
    std::printf(
        "temperature query (64 x 16):   median %8.1f us   p90 %8.1f us   (%d calls, idle run)\n",
        percentile(queries, 0.5), percentile(queries, 0.9), kQueryCount);

    // Calibrate the step count so each measurement takes about kSteppingSeconds.
    const double rough = steps_per_second(client, 50);
    const auto steps =
        std::max<std::int64_t>(100, static_cast<std::int64_t>(rough * kSteppingSeconds));

    // Whatever drift remains (the machine's load, the lattice's slow rearrangement) cancels to
    // first order: each queried measurement is compared with the unqueried ones beside it.
    std::vector<double> alone = {steps_per_second(client, steps)};
    std::vector<double> served;
    std::vector<double> ratios;
    std::vector<double> busy_queries;
    for (int r = 0; r < repeats; ++r) {
      std::atomic<bool> done = false;
      std::thread querier([&] {
        Client other(context, server.connection().endpoint);
        for (auto next = Clock::now(); !done; next += kQueryPeriod) {
          const auto start = Clock::now();
          other.call(temperature_query());
          busy_queries.push_back(seconds_since(start) * 1e6);
          std::this_thread::sleep_until(next + kQueryPeriod);
        }
      });
      served.push_back(steps_per_second(client, steps));
      done = true;
      querier.join();
      alone.push_back(steps_per_second(client, steps));
      ratios.push_back(served.back() / (0.5 * (alone[alone.size() - 2] + alone.back())));
    }
    std::printf("stepping alone:                median %8.1f steps/s  (%zu x %lld steps)\n",
                percentile(alone, 0.5), alone.size(), static_cast<long long>(steps));
    std::printf("stepping, queried at 10 Hz:    median %8.1f steps/s  (%zu x %lld steps)\n",
                percentile(served, 0.5), served.size(), static_cast<long long>(steps));
    std::printf("queried / alone:               median %8.3f  (each against the runs beside it)\n",
                percentile(ratios, 0.5));
    std::printf("temperature query while stepping: median %8.1f us   p90 %8.1f us   (%zu calls)\n",
                percentile(busy_queries, 0.5), percentile(busy_queries, 0.9), busy_queries.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_server: %s\n", e.what());
    fs::remove_all(data_dir);
    return 1;
  }
  fs::remove_all(data_dir);
  return 0;
}
