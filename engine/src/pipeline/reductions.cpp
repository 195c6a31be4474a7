#include "pipeline/reductions.hpp"

#include <algorithm>

#include "core/cross.hpp"
#include "core/parallel_for.hpp"

namespace powderdem {

void Incidence::build(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
                      const std::vector<std::int32_t>& wall_sphere) {
  const auto n = static_cast<std::size_t>(sphere_count);
  pair_first.assign(n + 1, 0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ++pair_first[pairs.a[k] + 1];
    ++pair_first[pairs.b[k] + 1];
  }
  for (std::size_t s = 0; s < n; ++s) pair_first[s + 1] += pair_first[s];
  slot_of_a.resize(pairs.size());
  slot_of_b.resize(pairs.size());
  std::vector<std::int32_t> next(pair_first.begin(), pair_first.end() - 1);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    slot_of_a[k] = next[pairs.a[k]]++;
    slot_of_b[k] = next[pairs.b[k]]++;
  }
  wall_first.assign(n + 1, 0);
  for (const std::int32_t s : wall_sphere) ++wall_first[s + 1];
  for (std::size_t s = 0; s < n; ++s) wall_first[s + 1] += wall_first[s];
}

void reduce_contacts_onto_bodies(const Incidence& incidence, const ContactResults& pairs,
                                 const ContactResults& walls, const Vector3& gravity_m_per_s2,
                                 bool pair_loads_summed, SphereArrays& spheres, BodyArrays& bodies,
                                 int threads) {
  parallel_for(threads, bodies.size(), [&](std::int64_t i) POWDERDEM_LOOP_BODY {
    Vector3 body_force = bodies.mass_kg[i] * gravity_m_per_s2;
    Vector3 body_torque = Vector3::Zero();
    const int first = bodies.first_sphere[i];
    for (int s = first; s < first + bodies.sphere_count[i]; ++s) {
      Vector3 force = Vector3::Zero();
      Vector3 torque = Vector3::Zero();
      if (pair_loads_summed) {
        force = spheres.force_n.col(s);
        torque = spheres.torque_n_m.col(s);
      } else {
        for (std::int32_t slot = incidence.pair_first[s]; slot < incidence.pair_first[s + 1];
             ++slot) {
          force += pairs.force_n.col(slot);
          torque += pairs.torque_n_m.col(slot);
        }
      }
      for (std::int32_t k = incidence.wall_first[s]; k < incidence.wall_first[s + 1]; ++k) {
        force += walls.force_n.col(k);
        torque += walls.torque_n_m.col(k);
      }
      spheres.force_n.col(s) = force;
      spheres.torque_n_m.col(s) = torque;
      body_force += force;
      body_torque += torque + cross(spheres.position_m.col(s) - bodies.position_m.col(i), force);
    }
    bodies.force_n.col(i) = body_force;
    bodies.torque_n_m.col(i) = body_torque;
  });
}

namespace {

struct OverlapScan {
  std::int64_t count = 0;
  double max_ratio = 0.0;
  std::int64_t max_sphere = -1;

  void note(double overlap_m, double smaller_radius_m, std::int64_t sphere) {
    ++count;
    consider(overlap_m, smaller_radius_m, sphere);
  }
  void consider(double overlap_m, double smaller_radius_m, std::int64_t sphere) {
    const double ratio = overlap_m / smaller_radius_m;
    if (ratio > max_ratio) {
      max_ratio = ratio;
      max_sphere = sphere;
    }
  }
  // `later` covers contacts after this scan's: it wins only with a strictly larger overlap.
  void append(const OverlapScan& later) {
    count += later.count;
    if (later.max_ratio > max_ratio) {
      max_ratio = later.max_ratio;
      max_sphere = later.max_sphere;
    }
  }
};

}  // namespace

ContactSummary summarise_contacts(const neighbor::SpherePairs& pairs,
                                  const ContactResults& pair_results, const WallCandidates& walls,
                                  const ContactResults& wall_results,
                                  const Eigen::VectorXd& sphere_radius_m, std::size_t wall_count,
                                  int threads) {
  std::vector<OverlapScan> chunks(static_cast<std::size_t>(std::max(1, threads)));
  const int used = parallel_chunks(
      threads, static_cast<std::int64_t>(pairs.size()),
      [&](int chunk, std::int64_t begin, std::int64_t end) {
        OverlapScan& scan = chunks[chunk];
        // Without a branch on `touching`: a pair that does not touch has
        // overlap 0, which never beats the running maximum (it starts at 0
        // and only a strictly larger ratio replaces it).
        for (std::int64_t k = begin; k < end; ++k) {
          const int a = pairs.a[k];
          scan.count += pair_results.touching[k];
          scan.consider(pair_results.overlap_m[k],
                        std::min(sphere_radius_m[a], sphere_radius_m[pairs.b[k]]), a);
        }
      });
  OverlapScan all;
  for (int c = 0; c < used; ++c) all.append(chunks[c]);

  ContactSummary summary;
  summary.wall_force_n.assign(wall_count, Vector3::Zero());
  for (std::size_t k = 0; k < walls.size(); ++k) {
    if (!wall_results.touching[k]) continue;
    const int s = walls.sphere[k];
    summary.wall_force_n[walls.wall[k]] -= wall_results.force_n.col(k);
    all.note(wall_results.overlap_m[k], sphere_radius_m[s], s);
  }
  summary.contact_count = all.count;
  summary.max_overlap_ratio = all.max_ratio;
  summary.max_overlap_sphere = all.max_sphere;
  return summary;
}

}  // namespace powderdem
