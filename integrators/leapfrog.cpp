#include "integrators/leapfrog.h"

#include "core/columns.h"

namespace forcelab {

void Leapfrog::advance(ParticleSet& p, float dt, const Evaluate& evaluate) {
  const float half = 0.5f * dt;
  // The opening kick and drift, on each chunk as the evaluation begins, and the closing kick on each range
  // as it finishes it (after a reorder: the pointers are taken there).
  evaluate(
      p,
      [&](std::uint32_t b, std::uint32_t e) {
        const auto x = p.position(), v = p.velocity(), a = p.acceleration();
        for (int k = 0; k < 3; ++k) {
          segment(v[k], b, e - b) += half * segment(a[k], b, e - b);
          segment(x[k], b, e - b) += dt * segment(v[k], b, e - b);
        }
      },
      [&](std::uint32_t b, std::uint32_t e) {
        const auto v = p.velocity(), a = p.acceleration();
        for (int k = 0; k < 3; ++k) segment(v[k], b, e - b) += half * segment(a[k], b, e - b);
      });
}

}  // namespace forcelab
