#include "integrators/leapfrog.h"

#include "core/columns.h"

namespace forcelab {

void Leapfrog::advance(ParticleSet& p, float dt, const Evaluate& evaluate) {
  const float half = 0.5f * dt;
  {
    const auto x = p.position(), v = p.velocity(), a = p.acceleration();
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      for (int k = 0; k < 3; ++k) {
        segment(v[k], b, m) += half * segment(a[k], b, m);
        segment(x[k], b, m) += dt * segment(v[k], b, m);
      }
    });
  }
  // The closing kick, on each range as the evaluation finishes it (after a reorder: the pointers are taken
  // there).
  evaluate(p, [&](std::uint32_t b, std::uint32_t e) {
    const auto v = p.velocity(), a = p.acceleration();
    for (int k = 0; k < 3; ++k) segment(v[k], b, e - b) += half * segment(a[k], b, e - b);
  });
}

}  // namespace forcelab
