#include "integrators/explicit_euler.h"

#include "core/columns.h"

namespace forcelab {

void ExplicitEuler::advance(ParticleSet& p, float dt, const Evaluate&) {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    for (int k = 0; k < 3; ++k) {
      segment(x[k], b, m) += dt * segment(v[k], b, m);
      segment(v[k], b, m) += dt * segment(a[k], b, m);
    }
    for (const auto& q : p.integrated())
      segment(p.column(q.value).data(), b, m) += dt * segment(p.column(q.rate).data(), b, m);
  });
}

}  // namespace forcelab
