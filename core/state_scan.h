#pragma once
// One pass over the state for the run guard (Simulation::step) and the stable-step estimates: the first
// particle whose position or velocity is not finite, and the largest speed and acceleration. The maxima
// are exact, so the same for any thread count.
#include <cstddef>

#include "core/particle_set.h"

namespace forcelab {

// The extremes of a state that a stable step depends on.
struct StateBounds {
  double max_speed = 0.0;         // m/s
  double max_acceleration = 0.0;  // m/s^2
};

struct StateScan {
  static constexpr std::size_t npos = ParticleSet::npos;
  std::size_t first_bad = npos;  // index of the first particle with a non-finite x, y, z, vx, vy or vz
  StateBounds bounds;            // meaningful only when first_bad is npos
};

// Without with_acceleration the acceleration is not read and bounds.max_acceleration is 0 (for a model
// whose stable step does not depend on it).
StateScan scan_state(const ParticleSet& p, bool with_acceleration = true);

// The same scan in pieces, for a caller that scans each range of particles while it is in cache
// (Simulation, as the evaluation finishes the particles): scan_part on each range, add the parts (in any
// order: the maxima and the count are exact), then scan_result.
struct ScanPart {
  float v2 = 0.0f, a2 = 0.0f;  // the largest |v|^2 and |a|^2
  float bad = 0.0f;            // how many particles fail the finiteness test
  void add(const ScanPart& o) {
    v2 = v2 < o.v2 ? o.v2 : v2, a2 = a2 < o.a2 ? o.a2 : a2;
    bad += o.bad;
  }
};
ScanPart scan_part(const ParticleSet& p, bool with_acceleration, std::size_t begin, std::size_t end);
StateScan scan_result(const ParticleSet& p, const ScanPart& whole);

// The index of the fastest particle and of the most accelerated one (the first of equals), for messages.
std::size_t fastest(const ParticleSet& p);
std::size_t most_accelerated(const ParticleSet& p);

}  // namespace forcelab
