#pragma once
// Per-particle state as structure of arrays. A body is what moves rigidly (a sphere today, a
// multisphere clump later); spheres are what touch. Forces are accumulated per sphere and then
// reduced onto the owning body, so clumps slot in without changing the contact loops.
//
// Each struct lists its arrays once, in `for_each_field`; resizing, selecting (removal and
// re-sorting), checkpoints and the tests' comparisons all walk that list. A new per-body or
// per-sphere array is one line there.

#include <cstdint>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace powderdem {

// kState: part of a run's state, archived in checkpoints and carried through removal and
// re-sorting. kWork: recomputed from the state at every step, only sized.
enum class FieldRole { kState, kWork };

namespace fields {

template <class T>
void resize(std::vector<T>& values, Eigen::Index n) {
  values.resize(static_cast<std::size_t>(n));
}
template <int Rows>
void resize(Eigen::Matrix<double, Rows, Eigen::Dynamic>& values, Eigen::Index n) {
  values.conservativeResize(Rows, n);
}
inline void resize(Eigen::VectorXd& values, Eigen::Index n) { values.conservativeResize(n); }

template <class T>
std::vector<T> select(const std::vector<T>& values, const std::vector<std::int32_t>& order) {
  std::vector<T> picked(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) picked[k] = values[order[k]];
  return picked;
}
template <int Rows>
Eigen::Matrix<double, Rows, Eigen::Dynamic> select(
    const Eigen::Matrix<double, Rows, Eigen::Dynamic>& values,
    const std::vector<std::int32_t>& order) {
  return values(Eigen::all, order);
}
inline Eigen::VectorXd select(const Eigen::VectorXd& values,
                              const std::vector<std::int32_t>& order) {
  return values(order);
}

// The bytes of a field, for digests and bitwise comparison.
template <class T>
std::pair<const void*, std::size_t> bytes(const std::vector<T>& values) {
  return {values.data(), sizeof(T) * values.size()};
}
template <class Dense>
requires std::is_base_of_v<Eigen::DenseBase<Dense>, Dense> std::pair<const void*, std::size_t>
bytes(const Dense& values) {
  return {values.data(), sizeof(typename Dense::Scalar) * static_cast<std::size_t>(values.size())};
}

}  // namespace fields

// for_each_field(visit) for a struct of arrays that lists its fields in a static each_field.
template <class Arrays>
struct FieldRegistry {
  template <class Visitor>
  void for_each_field(Visitor&& visit) {
    Arrays::each_field(static_cast<Arrays&>(*this), visit);
  }
  template <class Visitor>
  void for_each_field(Visitor&& visit) const {
    Arrays::each_field(static_cast<const Arrays&>(*this), visit);
  }
};

// Keeps the first min(size, n) entries of every field.
template <class Arrays>
void resize_fields(Arrays& arrays, Eigen::Index n) {
  arrays.for_each_field(
      [n](std::string_view, FieldRole, auto& field) { fields::resize(field, n); });
}

// Keeps the entries at `order`, in that order, of every kState field (a subset when bodies leave,
// a permutation when they are re-sorted); kWork fields are sized to match.
template <class Arrays>
void select_fields(Arrays& arrays, const std::vector<std::int32_t>& order) {
  arrays.for_each_field([&order](std::string_view, FieldRole role, auto& field) {
    if (role == FieldRole::kState) {
      field = fields::select(field, order);
    } else {
      fields::resize(field, static_cast<Eigen::Index>(order.size()));
    }
  });
}

struct BodyArrays : FieldRegistry<BodyArrays> {
  std::vector<std::int64_t> id;          // stable across removal and re-ordering
  std::vector<std::int32_t> population;  // index into SimulationConfig::populations
  Eigen::Matrix3Xd position_m;
  Eigen::Matrix3Xd velocity_m_per_s;
  Eigen::Matrix3Xd angular_velocity_rad_per_s;
  Eigen::Matrix3Xd force_n;     // of the last force evaluation: the next half kick uses it
  Eigen::Matrix3Xd torque_n_m;  // likewise
  Eigen::VectorXd mass_kg;
  Eigen::Matrix3Xd principal_inertia_kg_m2;  // the moments about the body-frame axes
  Eigen::Matrix4Xd orientation;              // unit quaternion (w, x, y, z), body frame to world
  std::vector<std::int32_t> shape;           // into the population's shapes; -1: a sphere
  Eigen::VectorXd equivalent_radius_m;       // of the sphere of equal volume: a sphere's own
  Eigen::VectorXd temperature_k;
  std::vector<std::int32_t> first_sphere;  // select_fields leaves the old sphere indices
  std::vector<std::int32_t> sphere_count;

  Eigen::Index size() const { return static_cast<Eigen::Index>(id.size()); }

  // The list itself: visit(name, role, field) for every array, in a fixed order.
  template <class Self, class Visitor>
  static void each_field(Self& self, Visitor& visit) {
    constexpr FieldRole state = FieldRole::kState;
    visit("id", state, self.id);
    visit("population", state, self.population);
    visit("position_m", state, self.position_m);
    visit("velocity_m_per_s", state, self.velocity_m_per_s);
    visit("angular_velocity_rad_per_s", state, self.angular_velocity_rad_per_s);
    visit("force_n", state, self.force_n);
    visit("torque_n_m", state, self.torque_n_m);
    visit("mass_kg", state, self.mass_kg);
    visit("principal_inertia_kg_m2", state, self.principal_inertia_kg_m2);
    visit("orientation", state, self.orientation);
    visit("shape", state, self.shape);
    visit("equivalent_radius_m", state, self.equivalent_radius_m);
    visit("temperature_k", state, self.temperature_k);
    visit("first_sphere", state, self.first_sphere);
    visit("sphere_count", state, self.sphere_count);
  }
};

struct SphereArrays : FieldRegistry<SphereArrays> {
  std::vector<std::int32_t> owner;  // body index
  std::vector<std::int32_t> material;
  Eigen::VectorXd radius_m;
  Eigen::Matrix3Xd offset_m;  // from the owner's centre of mass, in the body frame
  // Gathered from the owner before each force evaluation.
  Eigen::Matrix3Xd position_m;
  Eigen::Matrix3Xd velocity_m_per_s;
  // Gathered from the per-contact results, reduced onto the owner afterwards.
  Eigen::Matrix3Xd force_n;
  Eigen::Matrix3Xd torque_n_m;  // about the sphere centre

  Eigen::Index size() const { return static_cast<Eigen::Index>(owner.size()); }

  // The list itself: visit(name, role, field) for every array, in a fixed order.
  template <class Self, class Visitor>
  static void each_field(Self& self, Visitor& visit) {
    constexpr FieldRole state = FieldRole::kState;
    constexpr FieldRole work = FieldRole::kWork;
    visit("owner", state, self.owner);
    visit("material", state, self.material);
    visit("radius_m", state, self.radius_m);
    visit("offset_m", state, self.offset_m);
    visit("position_m", work, self.position_m);
    visit("velocity_m_per_s", work, self.velocity_m_per_s);
    visit("force_n", work, self.force_n);
    visit("torque_n_m", work, self.torque_n_m);
  }
};

}  // namespace powderdem
