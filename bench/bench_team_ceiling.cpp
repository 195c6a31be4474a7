// What N threads of the engine's team reach on this machine where the work divides exactly and no
// cache line moves between the cores: the ceiling for the "N threads ÷ one" figures of
// docs/benchmarks.md ("Thirteenth pass"). Two of its measurements run in rounds that alternate
// one thread and N in the same process:
// - compute: steps of three calls of the team, sized as a settled bench-settle-5k step's stages
//   on one thread (kick 34 us, contact pass 352 us, reductions 16 us), of arithmetic in
//   registers only. What it loses against N is the team's start and join and the time the host
//   takes a vCPU away (a call waits for its slowest thread).
// - sweep: the reductions' sweep (the engine's reduce_and_kick_spheres) over 5,000 bodies,
//   each chunk its own bodies, after a call that streams 4 MB of other data as the contact pass
//   does. What it loses beyond compute's is what splitting a short sweep from memory costs: on
//   the benchmark VM, in the host's slow state, each half took more than half the whole.
// Before them, how much time the host takes from each thread: each spins on the clock for a
// second, and every gap of 5 us or more between two readings is time it did not run.
//
//   build/bench/bench_team_ceiling [rounds] [threads]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/parallel_for.hpp"
#include "pipeline/reductions.hpp"
#include "powderdem/state.hpp"

namespace {

using powderdem::chunk_range;
using powderdem::for_each_chunk;
using powderdem::IndexRange;
using Clock = std::chrono::steady_clock;

constexpr int kMaxThreads = 64;
// Iterations of `registers_only` in a microsecond of one core, about, on the benchmark VM: on
// another machine the stages take other times, in the same proportions.
constexpr double kIterationsPerUs = 600.0;
constexpr double kStageUs[3] = {34.0, 352.0, 16.0};
constexpr int kComputeSteps = 2000;
constexpr int kBodies = 5000;
constexpr std::size_t kStreamedDoubles = 4 << 17;  // 4 MB
constexpr int kSweepSteps = 4000;
const powderdem::Vector3 kGravity{0.0, 0.0, -9.81};
constexpr double kHalfDtS = 5e-8;
constexpr double kGapSeconds = 1.0;  // each thread's spin on the clock
constexpr double kShortestGapUs = 5.0;

struct alignas(64) ChunkSink {
  double value = 0.0;
};

// Four independent chains that settle at 2: no overflow, no subnormals, no memory.
double registers_only(std::int64_t iterations, double seed) {
  double a = seed, b = seed + 1.0, c = seed + 2.0, d = seed + 3.0;
  for (std::int64_t i = 0; i < iterations; ++i) {
    a = a * 0.5 + 1.0;
    b = b * 0.5 + 1.0;
    c = c * 0.5 + 1.0;
    d = d * 0.5 + 1.0;
  }
  return a + b + c + d;
}

double us_since(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

// Microseconds a step of the three calls on `threads` threads.
double compute_step_us(int threads, std::vector<ChunkSink>& sinks) {
  const auto start = Clock::now();
  for (int step = 0; step < kComputeSteps; ++step) {
    for (const double stage_us : kStageUs) {
      const auto iterations = static_cast<std::int64_t>(stage_us * kIterationsPerUs) / threads;
      for_each_chunk(threads, [&](int chunk) {
        sinks[chunk].value += registers_only(iterations, 1.0 + chunk);
      });
    }
  }
  return us_since(start) / kComputeSteps;
}

struct SweepArrays {
  powderdem::BodyArrays bodies;
  powderdem::SphereArrays spheres;
  std::vector<double> streamed = std::vector<double>(kStreamedDoubles, 1.0);

  SweepArrays() {
    powderdem::resize_fields(bodies, kBodies);
    powderdem::resize_fields(spheres, kBodies);
    bodies.velocity_m_per_s.setConstant(1e-3);
    bodies.angular_velocity_rad_per_s.setConstant(1e-3);
    bodies.mass_kg.setConstant(1.4e-11);
    bodies.principal_inertia_kg_m2.setConstant(3e-21);
    spheres.force_n.setConstant(1e-9);
    spheres.torque_n_m.setConstant(1e-18);
  }
};

// Microseconds a call of the sweep on `threads` threads.
double sweep_call_us(int threads, SweepArrays& arrays) {
  double sweep_us = 0.0;
  for (int step = 0; step < kSweepSteps; ++step) {
    for_each_chunk(threads, [&](int chunk) {
      const IndexRange range = chunk_range(kStreamedDoubles, chunk, threads);
      for (std::int64_t i = range.begin; i < range.end; ++i) {
        arrays.streamed[i] = arrays.streamed[i] * 0.5 + 1.0;
      }
    });
    const auto start = Clock::now();
    for_each_chunk(threads, [&](int chunk) {
      powderdem::reduce_and_kick_spheres(kGravity, arrays.spheres, arrays.bodies,
                                         chunk_range(kBodies, chunk, threads), kHalfDtS);
    });
    sweep_us += us_since(start);
  }
  return sweep_us / kSweepSteps;
}

struct Gaps {
  std::int64_t count = 0;
  double seconds = 0.0;
};

// Each of `threads` chunks spins on the clock for kGapSeconds, and notes the gaps.
std::vector<Gaps> clock_gaps(int threads) {
  std::vector<Gaps> gaps(static_cast<std::size_t>(threads));
  for_each_chunk(threads, [&](int chunk) {
    Gaps found;
    const auto start = Clock::now();
    for (auto last = start;;) {
      const auto now = Clock::now();
      const double gap_s = std::chrono::duration<double>(now - last).count();
      last = now;
      if (gap_s >= 1e-6 * kShortestGapUs) {
        ++found.count;
        found.seconds += gap_s;
      }
      if (std::chrono::duration<double>(now - start).count() >= kGapSeconds) break;
    }
    gaps[chunk] = found;
  });
  return gaps;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// Alternates one thread and `threads` for `rounds` rounds; prints the medians and the ratio.
template <class Measure>
void compare(const char* what, const char* unit, int rounds, int threads, Measure measure) {
  measure(threads);  // the team started, caches warm
  std::vector<double> one, many, ratio;
  for (int round = 0; round < rounds; ++round) {
    one.push_back(measure(1));
    many.push_back(measure(threads));
    ratio.push_back(one.back() / many.back());
  }
  std::printf("%s: 1 thread %.1f us %s, %d threads %.1f: %.3f (median of %d rounds, %.3f-%.3f)\n",
              what, median(one), unit, threads, median(many), median(ratio), rounds,
              *std::min_element(ratio.begin(), ratio.end()),
              *std::max_element(ratio.begin(), ratio.end()));
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 5;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  if (rounds < 1 || rounds > 1000) {
    std::fprintf(stderr, "bench_team_ceiling: rounds must be in [1, 1000], got %s\n", argv[1]);
    return 2;
  }
  if (threads < 2 || threads > kMaxThreads) {
    std::fprintf(stderr, "bench_team_ceiling: threads must be in [2, %d], got %s\n", kMaxThreads,
                 argv[2]);
    return 2;
  }
  std::printf("time the host took, each thread spinning for %.0f s:", kGapSeconds);
  const std::vector<Gaps> gaps = clock_gaps(threads);
  for (std::size_t t = 0; t < gaps.size(); ++t) {
    std::printf("%s thread %zu %.2f %% in %lld gaps of %.0f us or more", t ? ";" : "", t,
                100.0 * gaps[t].seconds / kGapSeconds, static_cast<long long>(gaps[t].count),
                kShortestGapUs);
  }
  std::printf("\n");
  std::vector<ChunkSink> sinks(kMaxThreads);
  compare("compute, three calls a step", "a step", rounds, threads,
          [&](int team) { return compute_step_us(team, sinks); });
  SweepArrays arrays;
  compare("reductions' sweep over 5,000 bodies", "a call", rounds, threads,
          [&](int team) { return sweep_call_us(team, arrays); });
  double checksum = arrays.bodies.velocity_m_per_s(0, 0);
  for (const ChunkSink& sink : sinks) checksum += sink.value;
  std::printf("(checksum %g)\n", checksum);
  return 0;
}
