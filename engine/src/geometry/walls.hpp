#pragma once
// Where a sphere centre stands relative to each kind of wall, and the walls as the contact pass
// sees them in one step.

#include <algorithm>
#include <cmath>

#include "powderdem/config.hpp"

namespace powderdem {

struct WallProximity {
  Vector3 normal;   // unit, from the wall towards the sphere centre
  double distance;  // from the wall surface to the centre along `normal`; negative inside the wall
};

inline WallProximity plane_proximity(const Vector3& point_m, const Vector3& normal,
                                     const Vector3& centre) {
  return {normal, (centre - point_m).dot(normal)};
}

// The blade occupies x in [front - thickness, front] and z in [bottom, bottom + height], all y.
struct BladeShape {
  double front_x_m;
  double thickness_m;
  double bottom_z_m;
  double height_m;
};

inline WallProximity blade_proximity(const BladeShape& blade, const Vector3& centre) {
  const double x0 = blade.front_x_m - blade.thickness_m;
  const double x1 = blade.front_x_m;
  const double z0 = blade.bottom_z_m;
  const double z1 = blade.bottom_z_m + blade.height_m;
  const double cx = std::clamp(centre.x(), x0, x1);
  const double cz = std::clamp(centre.z(), z0, z1);
  const Vector3 outward(centre.x() - cx, 0.0, centre.z() - cz);
  const double distance = outward.norm();
  if (distance > 0.0) return {outward / distance, distance};
  // The centre is inside the blade: leave through the nearest face.
  const double depths[4] = {centre.x() - x0, x1 - centre.x(), centre.z() - z0, z1 - centre.z()};
  const Vector3 faces[4] = {-Vector3::UnitX(), Vector3::UnitX(), -Vector3::UnitZ(),
                            Vector3::UnitZ()};
  const int nearest = static_cast<int>(std::min_element(depths, depths + 4) - depths);
  return {faces[nearest], -depths[nearest]};
}

// One wall in the current step: its shape and position, how fast it moves, and what it is made
// of. The planes are fixed; the blade's entry is refreshed by the blade-motion stage.
struct Wall {
  enum class Shape { kPlane, kBox };
  Shape shape = Shape::kPlane;
  Vector3 point_m = Vector3::Zero();  // kPlane
  Vector3 normal = Vector3::UnitZ();  // kPlane
  BladeShape box{};                   // kBox
  Vector3 velocity_m_per_s = Vector3::Zero();
  double temperature_k = 0.0;
  int material = 0;
};

inline WallProximity wall_proximity(const Wall& wall, const Vector3& centre) {
  return wall.shape == Wall::Shape::kPlane ? plane_proximity(wall.point_m, wall.normal, centre)
                                           : blade_proximity(wall.box, centre);
}

inline Wall plane_wall(const PlaneWall& plane) {
  Wall wall;
  wall.point_m = plane.point_m;
  wall.normal = plane.normal;
  wall.temperature_k = plane.temperature_k;
  wall.material = plane.material;
  return wall;
}

}  // namespace powderdem
