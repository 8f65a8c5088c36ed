// leapfrog's kicks and drift run on each range as the evaluation begins and finishes it, inside the models'
// passes: compiled once per SIMD target (Highway), as the pair loops are. Element-wise, so the same bits on
// every target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "integrators/leapfrog.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "integrators/leapfrog.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {

// v += a dt/2, then (kDrift) x += v dt, on [b, e); integrated state q += q' dt/2 with the velocity, so that
// a rate of the positions and velocities alone is integrated to second order, as a velocity-dependent
// force is.
template <bool kDrift>
void kick(ParticleSet& p, float half, float dt, std::uint32_t b, std::uint32_t e) {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  for (int k = 0; k < 3; ++k) {
    float *xk = x[k], *vk = v[k];
    const float* ak = a[k];
    for (std::uint32_t i = b; i < e; ++i) {
      vk[i] += half * ak[i];
      if constexpr (kDrift) xk[i] += dt * vk[i];
    }
  }
  for (const auto& q : p.integrated()) {
    float* value = p.column(q.value).data();
    const float* rate = p.column(q.rate).data();
    for (std::uint32_t i = b; i < e; ++i) value[i] += half * rate[i];
  }
}

void LeapfrogKickDrift(ParticleSet& p, float half, float dt, std::uint32_t b, std::uint32_t e) {
  kick<true>(p, half, dt, b, e);
}
void LeapfrogKick(ParticleSet& p, float half, std::uint32_t b, std::uint32_t e) {
  kick<false>(p, half, 0.0f, b, e);
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab {

HWY_EXPORT(LeapfrogKickDrift);
HWY_EXPORT(LeapfrogKick);

void Leapfrog::advance(ParticleSet& p, float dt, const Evaluate& evaluate) {
  const float half = 0.5f * dt;
  // The opening kick and drift, on each chunk as the evaluation begins, and the closing kick on each range
  // as it finishes it (after a reorder: the pointers are taken there).
  evaluate(
      p,
      [&](std::uint32_t b, std::uint32_t e) {
        HWY_DYNAMIC_DISPATCH(LeapfrogKickDrift)
        (p, half, dt, b, e);
      },
      [&](std::uint32_t b, std::uint32_t e) {
        HWY_DYNAMIC_DISPATCH(LeapfrogKick)
        (p, half, b, e);
      });
}

}  // namespace forcelab
#endif  // HWY_ONCE
