#pragma once
// The reference study's measurements of a spreading run, taken from one state of the bodies:
// the surface flow ahead of the blade (V_avg), the powder temperature at the blade (T_blade),
// and the deposited layer behind it (P(x), P(z) per population, packing fraction, thickness,
// coordination). Each is a pure function of the bodies and the set-up, so the CLI, the run files
// and the server compute the same figures, and the tests can hand them synthetic body sets.
// Lengths in m, speeds in m/s, temperatures in K, densities P in 1/m.

#include <cstdint>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem/state.hpp"

namespace powderdem::analysis {

// Where things are when the state is taken.
struct SpreadingGeometry {
  double substrate_z_m = 0.0;
  double blade_front_x_m = 0.0;  // the face that pushes the heap (+x side)
  double blade_back_x_m = 0.0;   // the face the deposited layer leaves from
  double blade_bottom_z_m = 0.0;
  double blade_start_x_m = 0.0;  // the front face's position at the start: X = front - start
  double bed_end_x_m = 0.0;      // bodies at or past it are left out (the paper's x = 10 mm)
  double lower_y_m = 0.0;
  double width_y_m = 0.0;  // of the box, for the layer's volume
  bool periodic_y = true;
  double d50_m = 0.0;            // the bodies' median equivalent diameter

  double spreading_length_m() const { return blade_front_x_m - blade_start_x_m; }
  double gap_m() const { return blade_bottom_z_m - substrate_z_m; }
};

// The geometry of a run with a blade, with d50 from the bodies present (median of 2 r_eq).
// Throws std::invalid_argument when the config has no blade.
SpreadingGeometry spreading_geometry(const SimulationConfig& config, double blade_front_x_m,
                                     const BodyArrays& bodies);

// The median equivalent diameter of the bodies (0 for none).
double median_diameter_m(const BodyArrays& bodies);

// The free surface of a region, column by column: the highest body top (z + r_eq) of the bodies
// whose centre lies in each column of width `column_width_m` from x_begin_m on. NaN: no body.
struct FreeSurface {
  double x_begin_m = 0.0;
  double column_width_m = 0.0;
  std::vector<double> top_z_m;
  int column_of(double x_m) const;  // -1 outside
  double column_centre_m(std::size_t column) const;
};
FreeSurface free_surface(const BodyArrays& bodies, double x_begin_m, double x_end_m,
                         double column_width_m);

// The angle of repose of a ridge or heap lying on the substrate: the free surface in columns of
// `column_width_diameters` D50 over [x_begin_m, x_end_m), its highest column the peak, and on each
// flank a least-squares line through the tops between `fit_low_fraction` and `fit_high_fraction`
// of the peak's height above the substrate (the foot and the rounded crest left out).
struct HeapAngleSettings {
  double column_width_diameters = 2.0;
  double fit_low_fraction = 0.2;
  double fit_high_fraction = 0.8;
};
struct HeapAngle {
  double height_m = 0.0;       // of the peak's top above the substrate
  double peak_x_m = 0.0;
  double left_angle_deg = 0.0;   // NaN: fewer than three columns in the fit range
  double right_angle_deg = 0.0;
  double mean_angle_deg() const { return 0.5 * (left_angle_deg + right_angle_deg); }
};
HeapAngle heap_angle(const BodyArrays& bodies, double substrate_z_m, double d50_m,
                     double x_begin_m, double x_end_m, const HeapAngleSettings& settings = {});

// The surface flow ahead of the blade (the paper's Fig. 7): the heap runs from the blade's front
// face to its foot, the first column whose top is within `foot_height_diameters` D50 of the
// lowest top over the next `foot_window_diameters` D50 (where the surface has gone flat); V_avg
// is the mean speed of the bodies of the heap's columns whose centre is within
// `layer_thickness_diameters` D50 under their column's top.
struct SurfaceFlowSettings {
  double column_width_diameters = 2.0;
  double layer_thickness_diameters = 4.0;
  double foot_height_diameters = 1.5;
  double foot_window_diameters = 10.0;
};
struct SurfaceFlow {
  double spreading_length_m = 0.0;  // X
  double mean_speed_m_per_s = 0.0;  // V_avg; NaN when no body is in the layer
  std::int64_t body_count = 0;      // in the layer
  double heap_length_m = 0.0;       // blade front to foot
  double heap_height_m = 0.0;       // highest top above the substrate
  double heap_angle_deg = 0.0;      // of a line fitted to the heap's tops (NaN: too short)
};
SurfaceFlow surface_flow(const BodyArrays& bodies, const SpreadingGeometry& geometry,
                         const SurfaceFlowSettings& settings = {});

// T_blade: the mean temperature of the bodies whose centre is in the gap under and beside the
// blade, x in [back - behind, front + ahead], z in [substrate, blade bottom].
struct BladeRegionSettings {
  double behind_diameters = 4.0;
  double ahead_diameters = 4.0;
};
struct BladeTemperature {
  double spreading_length_m = 0.0;  // X
  double mean_temperature_k = 0.0;  // NaN when the region is empty
  std::int64_t body_count = 0;
};
BladeTemperature blade_temperature(const BodyArrays& bodies, const SpreadingGeometry& geometry,
                                   const BladeRegionSettings& settings = {});

// The deposited layer: bodies whose centre is behind the blade (x < back face) and in
// [x_begin_m, x_end_m). P(x) and P(z) per population are number densities normalised so that
// sum(P) * bin width = 1 (all zero for a population with no body there); z is the centre's
// height above the substrate.
struct LayerSettings {
  double x_begin_m = 0.0;
  double x_end_m = 0.0;  // also capped by the blade's back face and the bed end
  double x_bin_m = 0.0;  // 0: 0.1 mm, at least D50; widened to divide the layer exactly
  double z_bin_m = 0.0;  // 0: D50 / 6
  double z_max_m = 0.0;  // 0: 2 gaps
};
struct PopulationProfile {
  std::int64_t body_count = 0;
  std::vector<double> p_x_per_m;
  std::vector<double> p_z_per_m;
};
struct DepositedLayer {
  double x_begin_m = 0.0;
  double x_end_m = 0.0;
  double x_bin_m = 0.0;
  double z_bin_m = 0.0;
  std::vector<PopulationProfile> populations;  // by population index
  double thickness_m = 0.0;         // mean of the free surface's tops over the region's columns
  double packing_fraction = 0.0;    // body volume / (length x width x thickness)
  double coordination_number = 0.0; // mean number of touching bodies per body (NaN: no spheres)
  std::int64_t body_count = 0;
};
// `spheres` may be null: the coordination number is then NaN. Spheres touch when their centres
// are closer than the sum of their radii (images in y when the geometry is periodic in y).
DepositedLayer deposited_layer(const BodyArrays& bodies, const SphereArrays* spheres,
                               const SpreadingGeometry& geometry, int population_count,
                               const LayerSettings& settings);

// What a run records beside each series row, and each snapshot's layer, with the default
// settings: the layer from the blade's start to the bed end. For runs with a blade.
struct SpreadingSeries {
  SurfaceFlow surface_flow;
  BladeTemperature blade;
};
SpreadingSeries spreading_series(const Simulation& sim);
DepositedLayer deposited_layer(const Simulation& sim);

}  // namespace powderdem::analysis
