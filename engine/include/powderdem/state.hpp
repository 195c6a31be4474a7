#pragma once
// Per-particle state as structure of arrays. A body is what moves rigidly (a sphere today, a
// multisphere clump later); spheres are what touch. Forces are accumulated per sphere and then
// reduced onto the owning body, so clumps slot in without changing the contact loops.

#include <cstdint>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

namespace powderdem {

struct BodyArrays {
  std::vector<std::int64_t> id;          // stable across removal and re-ordering
  std::vector<std::int32_t> population;  // index into SimulationConfig::populations
  Eigen::Matrix3Xd position_m;
  Eigen::Matrix3Xd velocity_m_per_s;
  Eigen::Matrix3Xd angular_velocity_rad_per_s;
  Eigen::Matrix3Xd force_n;
  Eigen::Matrix3Xd torque_n_m;
  Eigen::VectorXd mass_kg;
  Eigen::VectorXd moment_of_inertia_kg_m2;  // isotropic: spheres
  Eigen::VectorXd temperature_k;
  std::vector<std::int32_t> first_sphere;
  std::vector<std::int32_t> sphere_count;

  Eigen::Index size() const { return static_cast<Eigen::Index>(id.size()); }
  // Keeps the first min(size, n) bodies.
  void resize(Eigen::Index n) {
    id.resize(n);
    population.resize(n);
    position_m.conservativeResize(3, n);
    velocity_m_per_s.conservativeResize(3, n);
    angular_velocity_rad_per_s.conservativeResize(3, n);
    force_n.conservativeResize(3, n);
    torque_n_m.conservativeResize(3, n);
    mass_kg.conservativeResize(n);
    moment_of_inertia_kg_m2.conservativeResize(n);
    temperature_k.conservativeResize(n);
    first_sphere.resize(n);
    sphere_count.resize(n);
  }
  // The bodies at `order`, in that order: a subset when bodies leave, a permutation when they are
  // re-sorted. first_sphere still indexes the old sphere arrays; the caller renumbers it.
  BodyArrays select(const std::vector<std::int32_t>& order) const {
    auto pick = [&order](const auto& values) {
      std::decay_t<decltype(values)> picked(order.size());
      for (std::size_t k = 0; k < order.size(); ++k) picked[k] = values[order[k]];
      return picked;
    };
    BodyArrays out;
    out.id = pick(id);
    out.population = pick(population);
    out.position_m = position_m(Eigen::all, order);
    out.velocity_m_per_s = velocity_m_per_s(Eigen::all, order);
    out.angular_velocity_rad_per_s = angular_velocity_rad_per_s(Eigen::all, order);
    out.force_n = force_n(Eigen::all, order);
    out.torque_n_m = torque_n_m(Eigen::all, order);
    out.mass_kg = mass_kg(order);
    out.moment_of_inertia_kg_m2 = moment_of_inertia_kg_m2(order);
    out.temperature_k = temperature_k(order);
    out.first_sphere = pick(first_sphere);
    out.sphere_count = pick(sphere_count);
    return out;
  }
};

struct SphereArrays {
  std::vector<std::int32_t> owner;  // body index
  std::vector<std::int32_t> material;
  Eigen::VectorXd radius_m;
  // Gathered from the owner before each force evaluation.
  Eigen::Matrix3Xd position_m;
  Eigen::Matrix3Xd velocity_m_per_s;
  // Accumulated by the contact loops, reduced onto the owner afterwards.
  Eigen::Matrix3Xd force_n;
  Eigen::Matrix3Xd torque_n_m;  // about the sphere centre

  Eigen::Index size() const { return static_cast<Eigen::Index>(owner.size()); }
};

}  // namespace powderdem
