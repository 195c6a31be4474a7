// The settling yardstick (issue 2): sphere-steps per second over the whole run and over its last
// 20,000 steps once the bed has settled, and where a settled step's time goes, stage by stage.
//
//   bench_settle [--threads N] [--steps N] [--set path=value]... [SCENE.json ...]
//   bench_settle --restart CKPT.h5 --steps N [--threads N] [--set path=value]...
//     --threads N   threads for the passes (default 1; 0: all cores)
//     --steps N     stop after N steps instead of at the scene's end time (the last 20,000 of
//                   them, or all when fewer, count as settled)
//     --set         a scene field for every scene, as `powderdem run --set` (e.g. heat={}); on a
//                   restart, applied as a mid-run change (heat.interval_steps=1)
//     --restart     continue a checkpoint (a bed settled by `powderdem run --checkpoint`) for
//                   --steps steps instead of settling a scene from its start
//   default scenes: scenes/bench-settle-5k.json and bench-settle-20k.json

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/io/checkpoint.hpp"
#include "powderdem/parallel.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"
#include "scene_with_settings.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::int64_t kSettledSteps = 20'000;

struct Options {
  int threads = 1;
  std::int64_t steps = 0;  // 0: to the scene's end time
  std::vector<std::string> assignments;  // path=value
  std::vector<std::string> scenes;
  std::string restart;
};

powderdem::Simulation start_simulation(const std::string& path, const Options& options) {
  using namespace powderdem;
  if (options.restart.empty()) {
    return Simulation(
        scene::resolve_scene(bench::load_scene_with(path, options.assignments)).config);
  }
  io::Checkpoint saved = io::read_checkpoint(options.restart);
  v1::Scene description = scene::parse_scene_json(saved.scene_json);
  Simulation sim(scene::resolve_scene(description).config, saved.state);
  bench::apply_settings(description, options.assignments);
  sim.update_parameters(scene::resolve_scene(description).config);
  return sim;
}

void measure(const std::string& path, const Options& options) {
  using namespace powderdem;
  const auto build_start = Clock::now();
  Simulation sim = start_simulation(path, options);
  sim.set_threads(options.threads);
  const double setup_s = std::chrono::duration<double>(Clock::now() - build_start).count();
  const auto total_steps =
      options.steps > 0 ? options.steps
                        : static_cast<std::int64_t>(
                              std::llround((sim.config().end_time_s - sim.time_s()) / sim.dt_s()));
  // Rates count spheres (a clump counts each of its spheres); the body count is printed beside.
  const std::int64_t spheres = sim.spheres().size();
  std::printf("%s: %lld bodies, %lld spheres, dt %.3g s, %lld steps, %d threads (setup %.2f s)\n",
              path.c_str(), static_cast<long long>(sim.bodies().size()),
              static_cast<long long>(spheres), sim.dt_s(), static_cast<long long>(total_steps),
              sim.threads(), setup_s);

  const auto start = Clock::now();
  const std::int64_t first_part = std::max<std::int64_t>(0, total_steps - kSettledSteps);
  constexpr std::int64_t kChunk = 10'000;
  for (std::int64_t done = 0; done < first_part; done += kChunk) {
    sim.step(std::min(kChunk, first_part - done));
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    std::fprintf(stderr, "\r  step %lld / %lld  %.3g sphere-steps/s   ",
                 static_cast<long long>(sim.step_index()), static_cast<long long>(total_steps),
                 static_cast<double>(spheres) * sim.step_index() / elapsed);
  }
  sim.set_profiling(true);
  const auto settled_start = Clock::now();
  sim.step(total_steps - first_part);
  const auto end = Clock::now();
  std::fprintf(stderr, "\n");

  const double total_s = std::chrono::duration<double>(end - start).count();
  const double settled_s = std::chrono::duration<double>(end - settled_start).count();
  const Diagnostics d = sim.diagnostics();
  std::printf("  overall   %.3e sphere-steps/s (%.1f s)\n",
              static_cast<double>(spheres) * total_steps / total_s, total_s);
  std::printf("  settled   %.3e sphere-steps/s over the last %lld steps (%.1f s)\n",
              static_cast<double>(spheres) * (total_steps - first_part) / settled_s,
              static_cast<long long>(total_steps - first_part), settled_s);
  std::printf(
      "  final     %lld contacts, kinetic energy %.3e J, max overlap %.2f%%, %lld list rebuilds\n",
      static_cast<long long>(d.contact_count), d.kinetic_energy_j, 100.0 * d.max_overlap_ratio,
      static_cast<long long>(d.neighbor_rebuilds));
  const LoadBalance balance = sim.load_balance();
  if (!balance.shares.empty()) {  // the pass ran split between threads
    std::printf("  balance   contact pass split");
    for (const double share : balance.shares) std::printf(" %.3f", share);
    std::printf(" (moved %lld times)\n", static_cast<long long>(balance.moves));
  }
  double profiled_s = 0.0;
  for (const auto& stage : sim.stage_profile()) profiled_s += stage.seconds;
  std::printf("  settled step by stage (%.1f us a step):\n",
              1e6 * settled_s / std::max<std::int64_t>(1, total_steps - first_part));
  for (const auto& stage : sim.stage_profile()) {
    if (stage.runs == 0) continue;
    std::printf("    %-14s %5.1f %%  %8.2f us a run\n", stage.name.c_str(),
                100.0 * stage.seconds / profiled_s,
                1e6 * stage.seconds / static_cast<double>(stage.runs));
  }
}

}  // namespace

Options parse(int argc, char** argv) {
  Options options;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if ((arg == "--threads" || arg == "--steps") && k + 1 < argc) {
      const long long value = std::stoll(argv[++k]);
      if (value < 0) throw std::invalid_argument(arg + " must be >= 0");
      if (arg == "--threads") {
        options.threads = static_cast<int>(std::min<long long>(value, powderdem::kMaxThreads));
      } else {
        options.steps = value;
      }
    } else if (arg == "--set" && k + 1 < argc) {
      options.assignments.push_back(argv[++k]);
    } else if (arg == "--restart" && k + 1 < argc) {
      options.restart = argv[++k];
    } else {
      options.scenes.push_back(arg);
    }
  }
  if (!options.restart.empty()) {
    if (!options.scenes.empty()) throw std::invalid_argument("--restart takes no scene");
    if (options.steps == 0) throw std::invalid_argument("--restart needs --steps");
    options.scenes = {options.restart};
  }
  if (options.scenes.empty()) {
    const auto dir = powderdem::scene::bundled_scene_dir();
    options.scenes = {(dir / "bench-settle-5k.json").string(),
                      (dir / "bench-settle-20k.json").string()};
  }
  return options;
}

int main(int argc, char** argv) {
  try {
    const Options options = parse(argc, argv);
    for (const std::string& s : options.scenes) measure(s, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_settle: %s\n", e.what());
    return 1;
  }
  return 0;
}
