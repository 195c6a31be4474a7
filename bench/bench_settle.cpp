// The settling yardstick (issue 2): sphere-steps per second on one thread, over the whole run and
// over its last 20,000 steps once the bed has settled.
//
//   bench_settle [SCENE.json ...]      default: scenes/bench-settle-5k.json and
//   bench-settle-20k.json

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::int64_t kSettledSteps = 20'000;

void measure(const std::string& path) {
  using namespace powderdem;
  const scene::ResolvedScene resolved = scene::resolve_scene(scene::load_scene_file(path));
  const auto build_start = Clock::now();
  Simulation sim(resolved.config);
  const double setup_s = std::chrono::duration<double>(Clock::now() - build_start).count();
  const auto total_steps =
      static_cast<std::int64_t>(std::llround(resolved.config.end_time_s / sim.dt_s()));
  const std::int64_t bodies = sim.bodies().size();
  std::printf("%s: %lld spheres, dt %.3g s, %lld steps (setup %.2f s)\n", path.c_str(),
              static_cast<long long>(bodies), sim.dt_s(), static_cast<long long>(total_steps),
              setup_s);

  const auto start = Clock::now();
  const std::int64_t first_part = std::max<std::int64_t>(0, total_steps - kSettledSteps);
  constexpr std::int64_t kChunk = 10'000;
  for (std::int64_t done = 0; done < first_part; done += kChunk) {
    sim.step(std::min(kChunk, first_part - done));
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    std::fprintf(stderr, "\r  step %lld / %lld  %.3g sphere-steps/s   ",
                 static_cast<long long>(sim.step_index()), static_cast<long long>(total_steps),
                 static_cast<double>(bodies) * sim.step_index() / elapsed);
  }
  const auto settled_start = Clock::now();
  sim.step(total_steps - first_part);
  const auto end = Clock::now();
  std::fprintf(stderr, "\n");

  const double total_s = std::chrono::duration<double>(end - start).count();
  const double settled_s = std::chrono::duration<double>(end - settled_start).count();
  const Diagnostics d = sim.diagnostics();
  std::printf("  overall   %.3e sphere-steps/s (%.1f s)\n",
              static_cast<double>(bodies) * total_steps / total_s, total_s);
  std::printf("  settled   %.3e sphere-steps/s over the last %lld steps (%.1f s)\n",
              static_cast<double>(bodies) * (total_steps - first_part) / settled_s,
              static_cast<long long>(total_steps - first_part), settled_s);
  std::printf(
      "  final     %lld contacts, kinetic energy %.3e J, max overlap %.2f%%, %lld list rebuilds\n",
      static_cast<long long>(d.contact_count), d.kinetic_energy_j, 100.0 * d.max_overlap_ratio,
      static_cast<long long>(d.neighbor_rebuilds));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes(argv + 1, argv + argc);
  if (scenes.empty()) {
    const auto dir = powderdem::scene::bundled_scene_dir();
    scenes = {(dir / "bench-settle-5k.json").string(), (dir / "bench-settle-20k.json").string()};
  }
  try {
    for (const std::string& s : scenes) measure(s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_settle: %s\n", e.what());
    return 1;
  }
  return 0;
}
