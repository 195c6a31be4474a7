// Neighbour-pair search on a random bed of PA12-sized spheres: the cell list against the O(N^2)
// oracle, so the cost of a list rebuild is known when tuning the skin.

#include <benchmark/benchmark.h>

#include "insertion/random.hpp"
#include "neighbor/brute_force.hpp"
#include "neighbor/cell_list.hpp"

namespace {

using namespace powderdem;

struct Bed {
  Eigen::Matrix3Xd position;
  Eigen::VectorXd radius;
  std::vector<std::int32_t> owner;
  PeriodicBox box;
};

// N spheres of 29.2-30 um diameter at a solid fraction of about 0.5, periodic in y.
Bed make_bed(int n) {
  const double d = 29.6e-6;
  const double side = std::cbrt(n * (3.14159 / 6.0) * d * d * d / 0.5);
  Domain domain;
  domain.upper_m = Vector3(side, side, side);
  Bed bed{Eigen::Matrix3Xd(3, n), Eigen::VectorXd(n), std::vector<std::int32_t>(n),
          PeriodicBox(domain)};
  Random random(7);
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) bed.position(axis, i) = random.uniform(0.0, side);
    bed.radius[i] = 0.5 * random.uniform(29.2e-6, 30e-6);
    bed.owner[i] = i;
  }
  return bed;
}

void BM_CellList(benchmark::State& state) {
  const Bed bed = make_bed(static_cast<int>(state.range(0)));
  neighbor::CellList cells;
  neighbor::SpherePairs pairs;
  for (auto _ : state) {
    cells.find_pairs({bed.position, bed.radius, bed.owner, bed.box, 3e-6}, pairs);
    benchmark::DoNotOptimize(pairs.a.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs.size());
  state.counters["spheres/s"] = benchmark::Counter(static_cast<double>(state.range(0)),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CellList)->Arg(5'000)->Arg(20'000)->Arg(40'000)->Unit(benchmark::kMillisecond);

void BM_BruteForce(benchmark::State& state) {
  const Bed bed = make_bed(static_cast<int>(state.range(0)));
  neighbor::SpherePairs pairs;
  for (auto _ : state) {
    neighbor::find_pairs_brute_force({bed.position, bed.radius, bed.owner, bed.box, 3e-6}, pairs);
    benchmark::DoNotOptimize(pairs.a.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs.size());
}
BENCHMARK(BM_BruteForce)->Arg(5'000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
