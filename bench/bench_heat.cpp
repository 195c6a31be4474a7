// The heat model's speed-accuracy knobs (issue 8), as figures for docs/benchmarks.md:
//
//   bench_heat substeps [--intervals 1,2,5,10,50] [--layer-ms T] [--threads N]
//     thermal sub-stepping (heat.interval_steps = n): the error of two spheres' conduction decay
//     against the analytic exponential, and the mean temperature of the heat-layer scene after
//     T ms (default 5) against n = 1, each with its wall time
//   bench_heat frozen SCENE.json [--set path=value]... [--until S] [--sample S] [--threads N]
//     the scene with heat.frozen_mechanics and without: the mean body temperature against time
//     (every --sample s, default 1 ms, up to --until s, default the scene's end), the largest
//     difference, and the wall times

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/parallel.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/simulation.hpp"
#include "scene_with_settings.hpp"

namespace {

using namespace powderdem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Options {
  std::string mode;
  std::vector<std::int64_t> intervals{1, 2, 5, 10, 50};
  double layer_ms = 5.0;
  std::string scene;
  std::vector<std::string> assignments;
  double until_s = 0.0;  // 0: the scene's end
  double sample_s = 1e-3;
  int threads = 0;
};

// Two PA12 spheres in contact, made 1e12 times denser (and c_p as much smaller, so m c stays)
// so that contact forces cannot move them, with heat 1e4 times faster than PA12's: the decay
// rate k pi a^2 (1/C_1 + 1/C_2) / Delta is then about 1e4 /s, for a run of one time constant.
SimulationConfig two_spheres(std::int64_t interval) {
  SimulationConfig c;
  c.domain.lower_m = Vector3::Constant(-0.5e-3);
  c.domain.upper_m = Vector3::Constant(0.5e-3);
  c.domain.periodic_y = false;
  Material m;
  m.density_kg_per_m3 *= 1e12;
  m.heat_capacity_j_per_kg_k /= 1e16;
  m.physical_youngs_modulus_pa = m.youngs_modulus_pa;
  m.thermal_conductivity_w_per_m_k = 0.05;
  c.materials = {m};
  c.populations = {Population{"pa12", 0, 30e-6, 30e-6, 393.0, {}}};
  c.models.tangential = TangentialModel::kNone;
  c.models.adhesion = AdhesionModel::kNone;
  c.models.thermal_softening = false;
  c.gravity_m_per_s2 = Vector3::Zero();
  c.time_step.fixed_dt_s = 1e-7;
  c.end_time_s = 1.0;
  HeatTransfer heat;
  heat.radiation = false;
  heat.reference_diameter_m = 30e-6;
  heat.interval_steps = interval;
  c.heat = heat;
  ExplicitInsertion spheres;
  ExplicitParticle a;
  a.radius_m = 15e-6;
  a.temperature_k = 400.0;
  ExplicitParticle b = a;
  b.position_m = Vector3(30e-6 - 0.15e-6, 0, 0);
  b.temperature_k = 380.0;
  spheres.particles = {a, b};
  c.insertions = {spheres};
  return c;
}

double decay_error(std::int64_t interval) {
  Simulation sim(two_spheres(interval));
  const double r = 15e-6;
  const double overlap = 0.15e-6;
  const double a = std::sqrt(0.5 * r * overlap);  // Hertz
  const double capacity = sim.bodies().mass_kg[0] * sim.config().materials[0].heat_capacity_j_per_kg_k;
  const double rate = 0.05 * 3.141592653589793 * a * a / (2 * r - overlap) * 2.0 / capacity;
  const auto steps = interval * std::llround(1.0 / (rate * sim.dt_s() * static_cast<double>(interval)));
  sim.step(steps);
  const double difference = sim.bodies().temperature_k[0] - sim.bodies().temperature_k[1];
  return difference / (20.0 * std::exp(-rate * sim.time_s())) - 1.0;
}

void substeps(const Options& o) {
  std::printf("| n (heat.interval_steps) | two-sphere decay: error against exp(-t/tau) at t = tau | heat-layer: mean T at %.3g ms (K) | difference to n = 1 (K) | wall time (s) | heat stage (us a step) |\n", o.layer_ms);
  std::printf("|---|---|---|---|---|---|\n");
  const std::string layer = (scene::bundled_scene_dir() / "heat-layer.json").string();
  double reference = 0.0;
  for (const std::int64_t n : o.intervals) {
    const double error = decay_error(n);
    v1::Scene description = bench::load_scene_with(layer, {"heat.interval_steps=" + std::to_string(n)});
    description.mutable_heat()->clear_frozen_mechanics();
    Simulation sim(scene::resolve_scene(description).config);
    sim.set_threads(o.threads);
    sim.set_profiling(true);
    const auto steps = std::llround(o.layer_ms * 1e-3 / sim.dt_s());
    const auto start = Clock::now();
    sim.step(steps);
    const double wall = seconds_since(start);
    const double mean = sim.diagnostics().mean_temperature_k;
    if (n == o.intervals.front()) reference = mean;
    double heat_s = 0.0;
    for (const StageTime& stage : sim.stage_profile())
      if (stage.name == "heat") heat_s = stage.seconds;
    std::printf("| %lld | %.2e | %.6f | %.1e | %.1f | %.1f |\n", static_cast<long long>(n), error,
                mean, mean - reference, wall, 1e6 * heat_s / static_cast<double>(steps));
    std::fflush(stdout);
  }
}

struct Trace {
  std::vector<double> time_s;
  std::vector<double> mean_temperature_k;
  double wall_s = 0.0;
  std::int64_t frozen_steps = 0;
  std::int64_t freezes = 0;
};

Trace trace(const SimulationConfig& config, const Options& o, const char* label) {
  Simulation sim(config);
  sim.set_threads(o.threads);
  Trace t;
  const double until = o.until_s > 0.0 ? o.until_s : config.end_time_s;
  const auto start = Clock::now();
  while (sim.time_s() < until - 0.5 * sim.dt_s()) {
    const double next = std::min(until, sim.time_s() + o.sample_s);
    sim.step(std::max<std::int64_t>(1, std::llround((next - sim.time_s()) / sim.dt_s())));
    const Diagnostics d = sim.diagnostics();
    t.time_s.push_back(sim.time_s());
    t.mean_temperature_k.push_back(d.mean_temperature_k);
    std::fprintf(stderr, "\r  %s: t = %.4f s, mean T %.3f K%s, %.0f s   ", label, sim.time_s(),
                 d.mean_temperature_k, d.heat && d.heat->mechanics_frozen ? " (frozen)" : "",
                 seconds_since(start));
  }
  std::fprintf(stderr, "\n");
  t.wall_s = seconds_since(start);
  const Diagnostics d = sim.diagnostics();
  if (d.heat) {
    t.frozen_steps = d.heat->frozen_steps;
    t.freezes = d.heat->freezes;
  }
  return t;
}

void frozen(const Options& o) {
  v1::Scene description = bench::load_scene_with(o.scene, o.assignments);
  if (!description.has_heat()) throw std::invalid_argument("the scene has no heat transfer");
  v1::Scene full = description;
  full.mutable_heat()->clear_frozen_mechanics();
  v1::Scene frozen = description;
  if (!frozen.heat().has_frozen_mechanics()) frozen.mutable_heat()->mutable_frozen_mechanics();
  const Trace a = trace(scene::resolve_scene(full).config, o, "full");
  const Trace b = trace(scene::resolve_scene(frozen).config, o, "frozen");
  std::printf("| t (s) | mean T, full coupling (K) | mean T, frozen mechanics (K) | difference (K) |\n");
  std::printf("|---|---|---|---|\n");
  double worst = 0.0;
  const std::size_t rows = std::min(a.time_s.size(), b.time_s.size());
  const std::size_t every = std::max<std::size_t>(1, rows / 20);
  for (std::size_t k = 0; k < rows; ++k) {
    const double difference = b.mean_temperature_k[k] - a.mean_temperature_k[k];
    worst = std::max(worst, std::abs(difference));
    if (k % every == 0 || k + 1 == rows) {
      std::printf("| %.4f | %.4f | %.4f | %+.2e |\n", a.time_s[k], a.mean_temperature_k[k],
                  b.mean_temperature_k[k], difference);
    }
  }
  std::printf("largest difference %.3e K; wall time full %.1f s, frozen %.1f s (%lld steps frozen, "
              "%lld freezes): speed-up %.2f\n",
              worst, a.wall_s, b.wall_s, static_cast<long long>(b.frozen_steps),
              static_cast<long long>(b.freezes), a.wall_s / b.wall_s);
}

std::vector<std::int64_t> parse_list(const std::string& text) {
  std::vector<std::int64_t> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const long long n = std::stoll(item);
    if (n < 1 || n > 1'000'000) throw std::invalid_argument("--intervals must be in [1, 1e6]");
    out.push_back(n);
  }
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  if (argc < 2) throw std::invalid_argument("usage: bench_heat substeps|frozen ... (see the source)");
  o.mode = argv[1];
  for (int k = 2; k < argc; ++k) {
    const std::string arg = argv[k];
    const bool has_value = k + 1 < argc;
    if (arg == "--intervals" && has_value) {
      o.intervals = parse_list(argv[++k]);
    } else if (arg == "--layer-ms" && has_value) {
      o.layer_ms = std::stod(argv[++k]);
      if (!(o.layer_ms > 0.0 && o.layer_ms <= 1000.0))
        throw std::invalid_argument("--layer-ms must be in (0, 1000]");
    } else if (arg == "--set" && has_value) {
      o.assignments.push_back(argv[++k]);
    } else if (arg == "--until" && has_value) {
      o.until_s = std::stod(argv[++k]);
    } else if (arg == "--sample" && has_value) {
      o.sample_s = std::stod(argv[++k]);
      if (!(o.sample_s > 0.0)) throw std::invalid_argument("--sample must be > 0");
    } else if (arg == "--threads" && has_value) {
      o.threads = std::clamp(std::stoi(argv[++k]), 0, kMaxThreads);
    } else if (o.mode == "frozen" && o.scene.empty()) {
      o.scene = arg;
    } else {
      throw std::invalid_argument("unknown argument '" + arg + "'");
    }
  }
  if (o.mode == "frozen" && o.scene.empty()) throw std::invalid_argument("frozen needs a scene");
  if (o.mode != "frozen" && o.mode != "substeps")
    throw std::invalid_argument("the mode is substeps or frozen, got '" + o.mode + "'");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    if (o.mode == "substeps") {
      substeps(o);
    } else {
      frozen(o);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_heat: %s\n", e.what());
    return 1;
  }
  return 0;
}
