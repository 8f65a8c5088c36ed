#include "integrators/symplectic_euler.h"

#include "core/columns.h"

namespace forcelab {

void SymplecticEuler::advance(ParticleSet& p, float dt, const Evaluate&) {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    for (int k = 0; k < 3; ++k) {
      segment(v[k], b, m) += dt * segment(a[k], b, m);
      segment(x[k], b, m) += dt * segment(v[k], b, m);
    }
    // Integrated state with the velocity, from its rate at the step's start.
    for (const auto& q : p.integrated())
      segment(p.column(q.value).data(), b, m) += dt * segment(p.column(q.rate).data(), b, m);
  });
}

}  // namespace forcelab
