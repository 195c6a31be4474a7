#include "powderdem/analysis/spreading.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "geometry/periodic_box.hpp"
#include "neighbor/cell_list.hpp"

namespace powderdem::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Far more bins than a real bed needs (a 1 m bed in columns of 20 um is 5e4), and 32 MiB of
// them: a domain far longer than its particles would otherwise allocate without bound.
constexpr double kMaxBins = 1 << 22;

int bin_count(double begin, double end, double width) {
  if (!(end > begin) || !(width > 0.0)) return 0;
  const double count = std::ceil((end - begin) / width - 1e-9);
  if (!(count <= kMaxBins)) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "the spreading analyses would lay %.3g bins of %.3g m over [%.6g, %.6g] m, over "
                  "their limit of %.0f: the domain is too long for its particles",
                  count, width, begin, end, kMaxBins);
    throw std::length_error(text);
  }
  return static_cast<int>(count);
}

// Normalises counts into a density with sum(P) * width = 1; all zero when there is nothing.
std::vector<double> density(const std::vector<std::int64_t>& counts, double width) {
  std::int64_t total = 0;
  for (const std::int64_t c : counts) total += c;
  std::vector<double> p(counts.size(), 0.0);
  if (total == 0) return p;
  for (std::size_t k = 0; k < counts.size(); ++k)
    p[k] = static_cast<double>(counts[k]) / (static_cast<double>(total) * width);
  return p;
}

// The slope, in degrees from the horizontal, of the least-squares line through (x, z); NaN
// for fewer than three points.
double fitted_angle_deg(const std::vector<std::pair<double, double>>& points) {
  if (points.size() < 3) return kNaN;
  double mx = 0.0, mz = 0.0;
  for (const auto& [x, z] : points) {
    mx += x;
    mz += z;
  }
  mx /= static_cast<double>(points.size());
  mz /= static_cast<double>(points.size());
  double sxx = 0.0, sxz = 0.0;
  for (const auto& [x, z] : points) {
    sxx += (x - mx) * (x - mx);
    sxz += (x - mx) * (z - mz);
  }
  if (sxx <= 0.0) return kNaN;
  return std::atan(std::abs(sxz / sxx)) * 180.0 / std::numbers::pi;
}

// The number of distinct other bodies each body's spheres touch.
std::vector<std::int32_t> touching_bodies(const BodyArrays& bodies, const SphereArrays& spheres,
                                          const SpreadingGeometry& geometry) {
  // The cells follow the spheres; only y is periodic, over the run's width.
  Domain domain;
  const double largest = spheres.radius_m.maxCoeff();
  domain.lower_m = spheres.position_m.rowwise().minCoeff().array() - 2.0 * largest;
  domain.upper_m = spheres.position_m.rowwise().maxCoeff().array() + 2.0 * largest;
  domain.periodic_x = false;
  domain.periodic_y = geometry.periodic_y;
  if (domain.periodic_y) {
    domain.lower_m.y() = geometry.lower_y_m;
    domain.upper_m.y() = geometry.lower_y_m + geometry.width_y_m;
  }
  const PeriodicBox box(domain);
  Eigen::Matrix3Xd wrapped = spheres.position_m;
  for (Eigen::Index s = 0; s < wrapped.cols(); ++s) box.wrap(wrapped.col(s));
  neighbor::CellList cells;
  neighbor::SpherePairs pairs;
  cells.find_pairs({wrapped, spheres.radius_m, spheres.owner, box, 0.0}, pairs);
  std::vector<std::pair<std::int32_t, std::int32_t>> body_pairs;
  body_pairs.reserve(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    std::int32_t a = spheres.owner[pairs.a[k]];
    std::int32_t b = spheres.owner[pairs.b[k]];
    if (a > b) std::swap(a, b);
    body_pairs.emplace_back(a, b);
  }
  std::sort(body_pairs.begin(), body_pairs.end());
  body_pairs.erase(std::unique(body_pairs.begin(), body_pairs.end()), body_pairs.end());
  std::vector<std::int32_t> touching(static_cast<std::size_t>(bodies.size()), 0);
  for (const auto& [a, b] : body_pairs) {
    ++touching[a];
    ++touching[b];
  }
  return touching;
}

}  // namespace

double median_diameter_m(const BodyArrays& bodies) {
  if (bodies.size() == 0) return 0.0;
  std::vector<double> d(bodies.equivalent_radius_m.data(),
                        bodies.equivalent_radius_m.data() + bodies.size());
  const auto middle = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), middle, d.end());
  return 2.0 * *middle;
}

SpreadingGeometry spreading_geometry(const SimulationConfig& config, double blade_front_x_m,
                                     const BodyArrays& bodies) {
  if (!config.blade) throw std::invalid_argument("the spreading analyses need a blade");
  SpreadingGeometry g;
  g.substrate_z_m = substrate_z_m(config);
  g.blade_front_x_m = blade_front_x_m;
  g.blade_back_x_m = blade_front_x_m - config.blade->thickness_m;
  g.blade_bottom_z_m = g.substrate_z_m + config.blade->gap_m;
  g.blade_start_x_m = config.blade->start_x_m;
  g.bed_end_x_m = std::isfinite(config.domain.removal_x_m) ? config.domain.removal_x_m
                                                           : config.domain.upper_m.x();
  g.lower_y_m = config.domain.lower_m.y();
  g.width_y_m = config.domain.upper_m.y() - config.domain.lower_m.y();
  g.periodic_y = config.domain.periodic_y;
  g.d50_m = median_diameter_m(bodies);
  return g;
}

double FreeSurface::column_centre_m(std::size_t column) const {
  return x_begin_m + (static_cast<double>(column) + 0.5) * column_width_m;
}

int FreeSurface::column_of(double x_m) const {
  if (!(x_m >= x_begin_m) || column_width_m <= 0.0) return -1;
  const auto column = static_cast<std::size_t>((x_m - x_begin_m) / column_width_m);
  return column < top_z_m.size() ? static_cast<int>(column) : -1;
}

FreeSurface free_surface(const BodyArrays& bodies, double x_begin_m, double x_end_m,
                         double column_width_m) {
  FreeSurface surface;
  surface.x_begin_m = x_begin_m;
  surface.column_width_m = column_width_m;
  surface.top_z_m.assign(static_cast<std::size_t>(bin_count(x_begin_m, x_end_m, column_width_m)),
                         kNaN);
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const double x = bodies.position_m(0, i);
    if (x >= x_end_m) continue;
    const int column = surface.column_of(x);
    if (column < 0) continue;
    const double top = bodies.position_m(2, i) + bodies.equivalent_radius_m[i];
    double& highest = surface.top_z_m[static_cast<std::size_t>(column)];
    if (std::isnan(highest) || top > highest) highest = top;
  }
  return surface;
}

HeapAngle heap_angle(const BodyArrays& bodies, double substrate_z_m, double d50_m,
                     double x_begin_m, double x_end_m, const HeapAngleSettings& settings) {
  HeapAngle heap;
  heap.left_angle_deg = kNaN;
  heap.right_angle_deg = kNaN;
  if (!(d50_m > 0.0)) return heap;
  const FreeSurface surface =
      free_surface(bodies, x_begin_m, x_end_m, settings.column_width_diameters * d50_m);
  const auto& tops = surface.top_z_m;
  std::size_t peak = tops.size();
  for (std::size_t c = 0; c < tops.size(); ++c)
    if (!std::isnan(tops[c]) && (peak == tops.size() || tops[c] > tops[peak])) peak = c;
  if (peak == tops.size()) return heap;
  heap.height_m = tops[peak] - substrate_z_m;
  heap.peak_x_m = surface.column_centre_m(peak);
  const double low = substrate_z_m + settings.fit_low_fraction * heap.height_m;
  const double high = substrate_z_m + settings.fit_high_fraction * heap.height_m;
  std::vector<std::pair<double, double>> left, right;
  for (std::size_t c = 0; c < tops.size(); ++c) {
    if (std::isnan(tops[c]) || tops[c] < low || tops[c] > high) continue;
    (c < peak ? left : right).emplace_back(surface.column_centre_m(c), tops[c]);
  }
  heap.left_angle_deg = fitted_angle_deg(left);
  heap.right_angle_deg = fitted_angle_deg(right);
  return heap;
}

SurfaceFlow surface_flow(const BodyArrays& bodies, const SpreadingGeometry& geometry,
                         const SurfaceFlowSettings& settings) {
  SurfaceFlow flow;
  flow.spreading_length_m = geometry.spreading_length_m();
  flow.mean_speed_m_per_s = kNaN;
  flow.heap_angle_deg = kNaN;
  const double d50 = geometry.d50_m;
  if (!(d50 > 0.0)) return flow;
  const FreeSurface surface = free_surface(bodies, geometry.blade_front_x_m, geometry.bed_end_x_m,
                                           settings.column_width_diameters * d50);
  const auto& tops = surface.top_z_m;
  const auto window = static_cast<std::size_t>(
      std::max(1.0, std::round(settings.foot_window_diameters / settings.column_width_diameters)));
  // The heap's foot: the first column from which the surface no longer falls by more than the
  // foot height over the next window (empty columns end the heap too: nothing there to flow).
  std::size_t foot = 0;
  while (foot < tops.size() && !std::isnan(tops[foot])) {
    double lowest_ahead = tops[foot];
    for (std::size_t c = foot + 1; c < std::min(tops.size(), foot + 1 + window); ++c)
      if (!std::isnan(tops[c])) lowest_ahead = std::min(lowest_ahead, tops[c]);
    if (tops[foot] - lowest_ahead < settings.foot_height_diameters * d50) break;
    ++foot;
  }
  flow.heap_length_m = static_cast<double>(foot) * surface.column_width_m;
  std::vector<std::pair<double, double>> heap_tops;
  for (std::size_t c = 0; c < foot; ++c) {
    flow.heap_height_m = std::max(flow.heap_height_m, tops[c] - geometry.substrate_z_m);
    heap_tops.emplace_back(surface.column_centre_m(c), tops[c]);
  }
  flow.heap_angle_deg = fitted_angle_deg(heap_tops);
  double speed_sum = 0.0;
  const double layer = settings.layer_thickness_diameters * d50;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    if (bodies.position_m(0, i) >= geometry.bed_end_x_m) continue;
    const int column = surface.column_of(bodies.position_m(0, i));
    if (column < 0 || static_cast<std::size_t>(column) >= foot) continue;
    if (bodies.position_m(2, i) < tops[static_cast<std::size_t>(column)] - layer) continue;
    speed_sum += bodies.velocity_m_per_s.col(i).norm();
    ++flow.body_count;
  }
  if (flow.body_count > 0) flow.mean_speed_m_per_s = speed_sum / static_cast<double>(flow.body_count);
  return flow;
}

BladeTemperature blade_temperature(const BodyArrays& bodies, const SpreadingGeometry& geometry,
                                   const BladeRegionSettings& settings) {
  BladeTemperature result;
  result.spreading_length_m = geometry.spreading_length_m();
  const double x0 = geometry.blade_back_x_m - settings.behind_diameters * geometry.d50_m;
  const double x1 = std::min(geometry.blade_front_x_m + settings.ahead_diameters * geometry.d50_m,
                             geometry.bed_end_x_m);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const double x = bodies.position_m(0, i);
    const double z = bodies.position_m(2, i);
    if (x < x0 || x >= x1 || z < geometry.substrate_z_m || z > geometry.blade_bottom_z_m) continue;
    sum += bodies.temperature_k[i];
    ++result.body_count;
  }
  result.mean_temperature_k =
      result.body_count > 0 ? sum / static_cast<double>(result.body_count) : kNaN;
  return result;
}

DepositedLayer deposited_layer(const BodyArrays& bodies, const SphereArrays* spheres,
                               const SpreadingGeometry& geometry, int population_count,
                               const LayerSettings& settings) {
  DepositedLayer layer;
  const double d50 = geometry.d50_m;
  layer.x_begin_m = settings.x_begin_m;
  layer.x_end_m = std::min({settings.x_end_m, geometry.blade_back_x_m, geometry.bed_end_x_m});
  const double length = layer.x_end_m - layer.x_begin_m;
  layer.x_bin_m = settings.x_bin_m > 0.0 ? settings.x_bin_m : std::max(d50, 1e-4);
  layer.z_bin_m = settings.z_bin_m > 0.0 ? settings.z_bin_m : d50 / 6.0;
  const double z_max = settings.z_max_m > 0.0 ? settings.z_max_m : 2.0 * geometry.gap_m();
  const int nx = bin_count(layer.x_begin_m, layer.x_end_m, layer.x_bin_m);
  // Bins of equal width that end exactly at the layer's end: a last bin reaching past it would
  // hold fewer bodies for its width and bias P(x) there.
  if (nx > 0) layer.x_bin_m = length / nx;
  const int nz = bin_count(0.0, z_max, layer.z_bin_m);
  layer.coordination_number = kNaN;
  layer.populations.resize(static_cast<std::size_t>(std::max(population_count, 0)));
  if (nx <= 0 || nz <= 0 || !(d50 > 0.0)) return layer;

  std::vector<std::vector<std::int64_t>> count_x(layer.populations.size(),
                                                 std::vector<std::int64_t>(nx, 0));
  std::vector<std::vector<std::int64_t>> count_z(layer.populations.size(),
                                                 std::vector<std::int64_t>(nz, 0));
  std::vector<bool> in_layer(static_cast<std::size_t>(bodies.size()), false);
  double body_volume = 0.0;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const double x = bodies.position_m(0, i);
    const double height = bodies.position_m(2, i) - geometry.substrate_z_m;
    if (x < layer.x_begin_m || x >= layer.x_end_m || height < 0.0) continue;
    const auto p = static_cast<std::size_t>(bodies.population[static_cast<std::size_t>(i)]);
    if (p >= layer.populations.size()) continue;
    in_layer[static_cast<std::size_t>(i)] = true;
    ++layer.body_count;
    ++layer.populations[p].body_count;
    const double r = bodies.equivalent_radius_m[i];
    body_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const int bx = std::min(static_cast<int>((x - layer.x_begin_m) / layer.x_bin_m), nx - 1);
    ++count_x[p][bx];
    const int bz = static_cast<int>(height / layer.z_bin_m);
    if (bz < nz) ++count_z[p][bz];
  }
  for (std::size_t p = 0; p < layer.populations.size(); ++p) {
    layer.populations[p].p_x_per_m = density(count_x[p], layer.x_bin_m);
    layer.populations[p].p_z_per_m = density(count_z[p], layer.z_bin_m);
  }

  const FreeSurface surface = free_surface(bodies, layer.x_begin_m, layer.x_end_m, 2.0 * d50);
  double top_sum = 0.0;
  int columns = 0;
  for (const double top : surface.top_z_m) {
    if (std::isnan(top)) continue;
    top_sum += top - geometry.substrate_z_m;
    ++columns;
  }
  layer.thickness_m = columns > 0 ? top_sum / columns : 0.0;
  if (layer.thickness_m > 0.0 && geometry.width_y_m > 0.0)
    layer.packing_fraction = body_volume / (length * geometry.width_y_m * layer.thickness_m);

  if (spheres != nullptr && spheres->size() > 0 && layer.body_count > 0) {
    const std::vector<std::int32_t> touching = touching_bodies(bodies, *spheres, geometry);
    std::int64_t sum = 0;
    for (Eigen::Index i = 0; i < bodies.size(); ++i)
      if (in_layer[static_cast<std::size_t>(i)]) sum += touching[static_cast<std::size_t>(i)];
    layer.coordination_number = static_cast<double>(sum) / static_cast<double>(layer.body_count);
  }
  return layer;
}

SpreadingSeries spreading_series(const Simulation& sim) {
  const SpreadingGeometry geometry =
      spreading_geometry(sim.config(), sim.blade_front_x_m(), sim.bodies());
  return {surface_flow(sim.bodies(), geometry), blade_temperature(sim.bodies(), geometry)};
}

DepositedLayer deposited_layer(const Simulation& sim) {
  const SpreadingGeometry geometry =
      spreading_geometry(sim.config(), sim.blade_front_x_m(), sim.bodies());
  LayerSettings settings;
  settings.x_begin_m = geometry.blade_start_x_m;
  settings.x_end_m = geometry.bed_end_x_m;
  return deposited_layer(sim.bodies(), &sim.spheres(), geometry,
                         static_cast<int>(sim.config().populations.size()), settings);
}

}  // namespace powderdem::analysis
