// The angle of repose of a collapsed column (scenes/repose-heap.json, docs/results.md):
//
//   bench_repose [SCENE.json] [--set path=value]... [--sample S] [--threads N]
//
// steps the scene to its end and prints, every --sample s of simulated time (default 5 ms), the
// kinetic energy against the rest scale sum m |g| d (the heap counts as at rest below 1e-7 of it,
// the frozen-mechanics rule), the heap's height and its flank angles (powderdem_analysis'
// heap_angle: column tops between 20 % and 80 % of the peak's height, one line per flank).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/analysis/spreading.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"
#include "scene_with_settings.hpp"

namespace {

using namespace powderdem;

int run(int argc, char** argv) {
  std::string scene_path = std::string(POWDERDEM_SOURCE_SCENE_DIR) + "/repose-heap.json";
  std::vector<std::string> assignments;
  double sample_s = 5e-3;
  int threads = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--set") {
      assignments.push_back(value());
    } else if (arg == "--sample") {
      sample_s = std::stod(value());
    } else if (arg == "--threads") {
      threads = std::stoi(value());
    } else {
      scene_path = arg;
    }
  }
  if (!(sample_s > 0.0)) throw std::invalid_argument("--sample must be > 0");
  const scene::ResolvedScene resolved =
      scene::resolve_scene(bench::load_scene_with(scene_path, assignments));
  Simulation sim(resolved.config);
  sim.set_threads(threads);
  const auto start = std::chrono::steady_clock::now();
  std::printf("%-9s %-11s %-9s %-9s %-8s %-8s %-8s\n", "t [ms]", "KE/rest", "bodies",
              "H [um]", "left", "right", "mean [deg]");
  while (!sim.finished()) {
    const auto steps = static_cast<std::int64_t>(std::ceil(sample_s / sim.dt_s()));
    sim.step(std::min<std::int64_t>(
        steps, static_cast<std::int64_t>(std::ceil((sim.config().end_time_s - sim.time_s()) /
                                                   sim.dt_s()))));
    const BodyArrays& bodies = sim.bodies();
    double kinetic = 0.0, rest_scale = 0.0;
    const double g = sim.config().gravity_m_per_s2.norm();
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      kinetic += 0.5 * bodies.mass_kg[i] * bodies.velocity_m_per_s.col(i).squaredNorm();
      rest_scale += bodies.mass_kg[i] * g * 2.0 * bodies.equivalent_radius_m[i];
    }
    const analysis::HeapAngle heap = analysis::heap_angle(
        bodies, substrate_z_m(sim.config()), analysis::median_diameter_m(bodies),
        sim.config().domain.lower_m.x(), sim.config().domain.upper_m.x());
    std::printf("%-9.2f %-11.3g %-9lld %-9.1f %-8.1f %-8.1f %-8.1f\n", sim.time_s() * 1e3,
                kinetic / rest_scale, static_cast<long long>(bodies.size()), heap.height_m * 1e6,
                heap.left_angle_deg, heap.right_angle_deg, heap.mean_angle_deg());
    std::fflush(stdout);
  }
  std::printf("wall time %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_repose: %s\n", e.what());
    return 2;
  }
}
