#pragma once
// powderdem works in SI units everywhere: metre, kilogram, second, kelvin, newton, pascal, joule,
// watt. Public names carry their unit as a suffix (`radius_m`, `temperature_k`) wherever it could
// be doubted.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace powderdem {

using Vector3 = Eigen::Vector3d;

namespace units {
inline constexpr double millimetre = 1e-3;  // m
inline constexpr double micrometre = 1e-6;  // m
inline constexpr double pi = 3.14159265358979323846;
inline constexpr double stefan_boltzmann_w_per_m2_k4 = 5.670374419e-8;
}  // namespace units

}  // namespace powderdem
