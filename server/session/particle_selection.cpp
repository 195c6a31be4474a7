#include "session/particle_selection.hpp"

#include <string>
#include <unordered_map>
#include <vector>

#include "protocol/status.hpp"
#include "protocol/validation.hpp"

namespace powderdem::server {

namespace {

constexpr std::string_view kField = "query.particles";

bool inside(const v1::Box& box, const Eigen::Matrix3Xd& position, Eigen::Index i) {
  return position(0, i) >= box.lower_m().x() && position(0, i) <= box.upper_m().x() &&
         position(1, i) >= box.lower_m().y() && position(1, i) <= box.upper_m().y() &&
         position(2, i) >= box.lower_m().z() && position(2, i) <= box.upper_m().z();
}

void append_triple(google::protobuf::RepeatedField<double>& out, const Eigen::Matrix3Xd& m,
                   Eigen::Index i) {
  out.Add(m(0, i));
  out.Add(m(1, i));
  out.Add(m(2, i));
}

std::vector<Eigen::Index> matching_bodies(const BodyArrays& bodies,
                                          const v1::ParticleSelection& selection) {
  auto wanted = [&](Eigen::Index i) {
    return !selection.has_region() || inside(selection.region(), bodies.position_m, i);
  };
  std::vector<Eigen::Index> matches;
  if (selection.ids().empty()) {
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      if (wanted(i)) matches.push_back(i);
    }
    return matches;
  }
  std::unordered_map<std::int64_t, Eigen::Index> index_of;
  index_of.reserve(bodies.id.size());
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    index_of.emplace(bodies.id[static_cast<std::size_t>(i)], i);
  }
  for (const std::int64_t id : selection.ids()) {
    const auto it = index_of.find(id);
    if (it != index_of.end() && wanted(it->second)) matches.push_back(it->second);
  }
  return matches;
}

}  // namespace

void check_selection(const v1::ParticleSelection& selection, std::int64_t limit) {
  const std::string field(kField);
  for (int f = 0; f < selection.fields_size(); ++f) {
    const int value = selection.fields(f);
    if (value == v1::PARTICLE_FIELD_UNSPECIFIED || !v1::ParticleField_IsValid(value)) {
      throw_invalid(field + ".fields[" + std::to_string(f) + "]",
                    "unknown particle field " + std::to_string(value));
    }
  }
  if (selection.has_region()) {
    const v1::Box& box = selection.region();
    const v1::Vector3* corners[2] = {&box.lower_m(), &box.upper_m()};
    const char* names[2] = {".region.lower_m", ".region.upper_m"};
    for (int c = 0; c < 2; ++c) {
      require_finite(corners[c]->x(), field + names[c] + ".x");
      require_finite(corners[c]->y(), field + names[c] + ".y");
      require_finite(corners[c]->z(), field + names[c] + ".z");
    }
    if (box.lower_m().x() > box.upper_m().x() || box.lower_m().y() > box.upper_m().y() ||
        box.lower_m().z() > box.upper_m().z()) {
      throw_invalid(field + ".region", "lower_m must not exceed upper_m");
    }
  }
  if (selection.max_count() < 0) {
    throw_invalid(field + ".max_count", "must be >= 0 (0: the server's limit)");
  }
  if (selection.max_count() > limit) {
    throw_status(v1::STATUS_CODE_RESOURCE_EXHAUSTED, field + ".max_count",
                 "at most " + std::to_string(limit) + " particles per query (--max-particles)");
  }
}

v1::ParticleData select_particles(const BodyArrays& bodies, const SphereArrays& spheres,
                                  const v1::ParticleSelection& selection, std::int64_t limit) {
  bool want[v1::ParticleField_ARRAYSIZE] = {};
  if (selection.fields().empty()) {
    want[v1::PARTICLE_FIELD_ID] = want[v1::PARTICLE_FIELD_POSITION] = true;
  }
  for (const int f : selection.fields()) want[f] = true;

  const std::vector<Eigen::Index> matches = matching_bodies(bodies, selection);
  const std::int64_t cap = selection.max_count() > 0 ? selection.max_count() : limit;
  const std::size_t count = std::min(matches.size(), static_cast<std::size_t>(cap));

  v1::ParticleData out;
  out.set_matched(static_cast<std::int64_t>(matches.size()));
  // Sphere data counts against the same limit: the answer stops before the body whose spheres
  // would pass it.
  std::int64_t spheres_listed = 0;
  std::size_t listed = 0;
  for (; listed < count; ++listed) {
    const Eigen::Index i = matches[listed];
    const auto body = static_cast<std::size_t>(i);
    if (want[v1::PARTICLE_FIELD_SPHERES]) {
      spheres_listed += bodies.sphere_count[body];
      if (spheres_listed > limit) break;
    }
    if (want[v1::PARTICLE_FIELD_ID]) out.add_id(bodies.id[body]);
    if (want[v1::PARTICLE_FIELD_POSITION]) {
      append_triple(*out.mutable_position_m(), bodies.position_m, i);
    }
    if (want[v1::PARTICLE_FIELD_VELOCITY]) {
      append_triple(*out.mutable_velocity_m_per_s(), bodies.velocity_m_per_s, i);
    }
    if (want[v1::PARTICLE_FIELD_ANGULAR_VELOCITY]) {
      append_triple(*out.mutable_angular_velocity_rad_per_s(), bodies.angular_velocity_rad_per_s,
                    i);
    }
    if (want[v1::PARTICLE_FIELD_RADIUS]) out.add_radius_m(bodies.equivalent_radius_m[i]);
    if (want[v1::PARTICLE_FIELD_TEMPERATURE]) out.add_temperature_k(bodies.temperature_k[i]);
    if (want[v1::PARTICLE_FIELD_POPULATION]) out.add_population(bodies.population[body]);
    if (want[v1::PARTICLE_FIELD_ORIENTATION]) {
      for (int c = 0; c < 4; ++c) out.add_orientation(bodies.orientation(c, i));
    }
    if (want[v1::PARTICLE_FIELD_SHAPE]) out.add_shape(bodies.shape[body]);
    if (want[v1::PARTICLE_FIELD_SPHERES]) {
      const std::int32_t first = bodies.first_sphere[body];
      out.add_sphere_count(bodies.sphere_count[body]);
      for (std::int32_t s = first; s < first + bodies.sphere_count[body]; ++s) {
        append_triple(*out.mutable_sphere_position_m(), spheres.position_m, s);
        out.add_sphere_radius_m(spheres.radius_m[s]);
      }
    }
  }
  out.set_count(static_cast<std::int64_t>(listed));
  return out;
}

}  // namespace powderdem::server
