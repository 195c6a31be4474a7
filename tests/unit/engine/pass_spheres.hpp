#pragma once
// The sphere and body arrays a contact pass reads (ContactInputs), for tests: `count` spheres of
// one radius, each its own body, at rest at the origin, of the default material at 300 K.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pipeline/contact_pass.hpp"

namespace powderdem {

struct PassSpheres {
  PassSpheres(int count, double radius)
      : position_m(Eigen::Matrix3Xd::Zero(3, count)),
        velocity_m_per_s(Eigen::Matrix3Xd::Zero(3, count)),
        radius_m(Eigen::VectorXd::Constant(count, radius)),
        owner(static_cast<std::size_t>(count)),
        material(static_cast<std::size_t>(count), 0),
        angular_velocity_rad_per_s(Eigen::Matrix3Xd::Zero(3, count)),
        temperature_k(Eigen::VectorXd::Constant(count, 300.0)) {
    for (int s = 0; s < count; ++s) owner[static_cast<std::size_t>(s)] = s;
  }

  ContactInputs inputs(double dt_s) const {
    return {position_m,
            velocity_m_per_s,
            radius_m,
            owner,
            material,
            angular_velocity_rad_per_s,
            temperature_k,
            table,
            settings,
            dt_s,
            0.0};
  }

  Eigen::Matrix3Xd position_m;
  Eigen::Matrix3Xd velocity_m_per_s;
  Eigen::VectorXd radius_m;
  std::vector<std::int32_t> owner;
  std::vector<std::int32_t> material;
  Eigen::Matrix3Xd angular_velocity_rad_per_s;
  Eigen::VectorXd temperature_k;
  contact::MaterialPairTable table{std::vector<Material>{Material{}}};
  contact::ContactSettings settings;
};

}  // namespace powderdem
