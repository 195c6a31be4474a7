#pragma once
// The bounds resolve_scene holds every scene to, beyond "positive" and "finite": each count,
// interval and ratio that drives a loop, a wait or an allocation has one, so that no scene (from
// a file or from a client of the server) can make a run loop without end, overflow a counter or
// ask for memory out of proportion to its particles. docs/scenes.md lists them with their
// reasons; a violation is a ConfigError naming the field and the limit.

#include <cstdint>

namespace powderdem::scene::limits {

// Steps from the start to end_time_s: step counters are int64 and step counts are converted to
// and from doubles, which hold every integer up to 2^53 exactly (2^10 below int64's range).
constexpr double kMaxSteps = 9007199254740992.0;  // 2^53

// Outputs of one run over its end time: an output interval may not be shorter than the time step
// (output is due at most once per step), and the cadence's counters stay far from overflow.
constexpr double kMaxSnapshots = 1e5;
constexpr double kMaxSeriesRows = 1e7;

// Bodies or spheres a scene may ask for (the estimate of its insertions, and each lattice axis):
// the engine indexes spheres with 32-bit integers, and this is far above what fits in memory.
constexpr double kMaxBodies = 1e8;

// List lengths whose cost grows faster than linearly: the material pair table (materials^2), the
// time-step estimate (populations^2), the wall candidates tested for every sphere at a rebuild.
constexpr int kMaxMaterials = 1000;
constexpr int kMaxPopulations = 1000;  // also the shares of one random insertion
constexpr int kMaxWalls = 100;
constexpr int kMaxInsertions = 1000;

// Random insertion tries per insertion (about a microsecond each): a region too full for the
// target stops after this many rather than never.
constexpr std::int64_t kMaxInsertionAttempts = 100'000'000;

// The speed guard (guards.max_speed_m_per_s), which also bounds the blade's speed and the
// speeds of listed particles: a body at 10 km/s in a powder bed is a blow-up whatever the scene.
constexpr double kMaxGuardSpeedMPerS = 1e4;

// The impact speeds that set a Hertz contact time (the time step's estimate, a restitution
// target's dissipation): the contact time grows as v^(-1/5), so a speed near zero (1e-308 gives
// 1e61 times the time at 1 m/s) would pass any time step as stable.
constexpr double kMinImpactSpeedMPerS = 1e-4;

// Cadences counted in steps (the guards, the thermal update, the freeze check).
constexpr std::int64_t kMaxIntervalSteps = 1'000'000;

// The neighbour list's skin, in largest diameters: the listed pairs per sphere grow with the cube
// of (diameter + skin).
constexpr double kMaxSkinDiameters = 10.0;

// Magnitudes whose products the engine forms (masses d^3, inertias d^5, Hertz stiffness, T^4 of
// radiation): inside these ranges every derived quantity stays a normal double.
constexpr double kMinDiameterM = 1e-9;
constexpr double kMaxDiameterM = 1.0;
constexpr double kMinDensityKgPerM3 = 1e-2;
constexpr double kMaxDensityKgPerM3 = 1e5;
constexpr double kMinModulusPa = 1.0;
constexpr double kMaxModulusPa = 1e13;
constexpr double kMaxTemperatureK = 1e4;
constexpr double kMaxDomainExtentM = 1e3;
// Surface energies of solids are below a few J/m^2; the JKR reach grows with gamma^(2/3).
constexpr double kMaxSurfaceEnergyJPerM2 = 10.0;

}  // namespace powderdem::scene::limits
