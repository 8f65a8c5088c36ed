// External accelerations, compiled once per SIMD target (Highway) like the pair loops: they run inside the
// models' passes, on each range as it is finished, where the vector width counts.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "core/external.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include "core/external.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {

// One pass over the particles, a chunk per thread. Gravity adds only its non-zero components. A wall does
// work only where a particle has crossed it: each block of particles is tested against the box along an
// axis first (a vectorised compare of one column), and only a block with a particle outside is walked one
// particle at a time.
void AddExternal(ParticleSet& p, const External& e, std::size_t begin, std::size_t end) {
  constexpr std::size_t kBlock = 256;
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  const float kw = e.wall_stiffness, cw = e.wall_damping;
  for (int k = 0; k < 3; ++k) {
    if (e.gravity[k] != 0.0f) {
      const float g = e.gravity[k];
      float* ak = a[k];
      for (std::size_t i = begin; i < end; ++i) ak[i] += g;
    }
    if (!e.walls[k]) continue;
    const float lo = e.box_min[k], hi = e.box_max[k];
    const float *xk = x[k], *vk = v[k];
    float* ak = a[k];
    for (std::size_t i0 = begin; i0 < end; i0 += kBlock) {
      const std::size_t i1 = std::min(end, i0 + kBlock);
      int outside = 0;
#pragma omp simd reduction(| : outside)
      for (std::size_t i = i0; i < i1; ++i) outside |= int(xk[i] < lo) | int(xk[i] > hi);
      if (!outside) continue;
      for (std::size_t i = i0; i < i1; ++i) {
        if (xk[i] < lo)  // inward normal +e_k
          ak[i] += kw * (lo - xk[i]) - cw * vk[i];
        else if (xk[i] > hi)  // inward normal -e_k: v_n = -v
          ak[i] -= kw * (xk[i] - hi) + cw * vk[i];
      }
    }
  }
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include "core/columns.h"

namespace forcelab {

HWY_EXPORT(AddExternal);

void add_external(ParticleSet& p, const External& e, std::size_t begin, std::size_t end) {
  HWY_DYNAMIC_DISPATCH(AddExternal)(p, e, begin, end);
}

void add_external(ParticleSet& p, const External& e) {
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) { add_external(p, e, b, b + m); });
}

double external_potential_energy(const ParticleSet& p, const External& e, double mass) {
  double c[3];
  for (int k = 0; k < 3; ++k) c[k] = e.gravity[k] < 0.0f ? e.box_min[k] : e.box_max[k];
  const float* x[3] = {p.x.data(), p.y.data(), p.z.data()};
  double gravity = 0.0, walls = 0.0;
  const std::size_t kinds = p.kinds();
  const float* kind = kinds == ParticleSet::npos ? nullptr : p.column(kinds).data();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      if (kind && kind[i] != float(std::uint8_t(Kind::kFluid))) break;  // held in place: no energy in play
      const double xi = x[k][i];
      gravity -= double(e.gravity[k]) * (xi - c[k]);
      if (e.walls[k]) {
        const double d = xi < e.box_min[k] ? e.box_min[k] - xi : xi > e.box_max[k] ? xi - e.box_max[k] : 0.0;
        walls += d * d;
      }
    }
  return mass * (gravity + 0.5 * double(e.wall_stiffness) * walls);
}

}  // namespace forcelab
#endif  // HWY_ONCE
