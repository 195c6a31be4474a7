#pragma once
// Query's particle selection: bodies in a region and/or with given ids, as packed arrays of the
// requested fields.

#include <cstdint>

#include "powderdem/state.hpp"
#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

// Refuses (RequestError under `query.particles`) unknown fields, a non-finite or inverted
// region, a negative max_count, and a max_count above `limit` (RESOURCE_EXHAUSTED).
void check_selection(const v1::ParticleSelection& selection, std::int64_t limit);

// The bodies matching every given criterion (centre inside the region, inclusive; id listed),
// in the order of `ids` when given and of the body arrays otherwise, cut to max_count (0:
// `limit`). `matched` tells how many matched before the cut. A body's radius is that of its
// first sphere. The selection must have passed check_selection.
v1::ParticleData select_particles(const BodyArrays& bodies, const SphereArrays& spheres,
                                  const v1::ParticleSelection& selection, std::int64_t limit);

}  // namespace powderdem::server
