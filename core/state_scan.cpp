// The guard's scan runs inside the models' passes, on each range as it is finished: compiled once per SIMD
// target (Highway), as the pair loops are. Its maxima and its count are the same in any order.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "core/state_scan.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "core/state_scan.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <omp.h>

#include "core/columns.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
namespace {

// 0 for a finite position and speed, NaN otherwise: x - x is 0 for a finite x and NaN for NaN or an
// infinity. Plain arithmetic, so the scan's loop vectorises.
inline float finiteness(float x, float y, float z, float v2) {
  return (x - x) + (y - y) + (z - z) + (v2 - v2);
}

template <bool kAcceleration>
ScanPart scan_columns(const ParticleSet& p, std::size_t begin, std::size_t end) {
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  const float *ax = p.ax.data(), *ay = p.ay.data(), *az = p.az.data();
  float v2max = 0.0f, a2max = 0.0f, bad = 0.0f;
#pragma omp simd reduction(max : v2max, a2max) reduction(+ : bad)
  for (std::size_t i = begin; i < end; ++i) {
    const float v2 = vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i];
    bad += finiteness(x[i], y[i], z[i], v2) == 0.0f ? 0.0f : 1.0f;
    v2max = std::max(v2max, v2);
    if constexpr (kAcceleration) a2max = std::max(a2max, ax[i] * ax[i] + ay[i] * ay[i] + az[i] * az[i]);
  }
  return {v2max, a2max, bad};
}

}  // namespace

// One vectorised pass over the range's columns: the largest |v|^2 (and |a|^2 with the acceleration), and
// the count of particles that fail the finiteness test.
ScanPart ScanPartOf(const ParticleSet& p, bool with_acceleration, std::size_t begin, std::size_t end) {
  return with_acceleration ? scan_columns<true>(p, begin, end) : scan_columns<false>(p, begin, end);
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab {

HWY_EXPORT(ScanPartOf);

namespace {

// 0 for a finite position and speed, NaN otherwise: x - x is 0 for a finite x and NaN for NaN or an
// infinity. Plain arithmetic, so the scan's loop vectorises.
inline float finiteness(float x, float y, float z, float v2) {
  return (x - x) + (y - y) + (z - z) + (v2 - v2);
}

}  // namespace

ScanPart scan_part(const ParticleSet& p, bool with_acceleration, std::size_t begin, std::size_t end) {
  return HWY_DYNAMIC_DISPATCH(ScanPartOf)(p, with_acceleration, begin, end);
}

// The common case, a healthy state, needs nothing more than the parts; only a state that fails the
// finiteness test, or a caller that wants the particles, pays for a second pass that finds them.
StateScan scan_result(const ParticleSet& p, const ScanPart& whole) {
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  StateScan s;
  s.bounds.max_speed = std::sqrt(double(whole.v2));
  s.bounds.max_acceleration = std::sqrt(double(whole.a2));
  if (whole.bad > 0.0f)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!(finiteness(x[i], y[i], z[i], vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]) == 0.0f)) {
        s.first_bad = i;
        break;
      }
  return s;
}

// A part per thread, its chunk of the particles.
StateScan scan_state(const ParticleSet& p, bool with_acceleration) {
  float v2 = 0.0f, a2 = 0.0f, bad = 0.0f;
#pragma omp parallel reduction(max : v2, a2) reduction(+ : bad)
  {
    const auto [begin, end] = chunk(p.size(), omp_get_thread_num(), omp_get_num_threads());
    const ScanPart part = scan_part(p, with_acceleration, begin, end);
    v2 = part.v2, a2 = part.a2, bad = part.bad;
  }
  return scan_result(p, {v2, a2, bad});
}

namespace {

// The index of the largest |(c0, c1, c2)| over the particles, the first of equals.
std::size_t largest(const Column& c0, const Column& c1, const Column& c2, std::size_t n) {
  std::size_t best = StateScan::npos;
  float max2 = -1.0f;
  for (std::size_t i = 0; i < n; ++i)
    if (const float m2 = c0[i] * c0[i] + c1[i] * c1[i] + c2[i] * c2[i]; m2 > max2) max2 = m2, best = i;
  return best;
}

}  // namespace

std::size_t fastest(const ParticleSet& p) {
  return largest(p.vx, p.vy, p.vz, p.size());
}

std::size_t most_accelerated(const ParticleSet& p) {
  return largest(p.ax, p.ay, p.az, p.size());
}

}  // namespace forcelab
#endif  // HWY_ONCE
