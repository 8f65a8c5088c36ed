#pragma once
// What a model hands the pair-loop engine: a pair kernel, the per-particle columns it reads and the sums
// it writes. The engine (engine/pair_loop-inl.h) owns everything else: meeting each pair once, the thread
// schedule that keeps results deterministic, the SIMD blocks and their masks, clearing the sums, and the
// calls that finish each particle.
//
// A pair kernel is a small struct:
//
//   struct MyKernel {
//     static constexpr int kInputs = 3;    // per-particle columns read besides the position
//     static constexpr int kOutputs = 3;   // per-particle sums written
//     // j's share of output o against i's: Share::kOpposite for an equal-and-opposite term (a force),
//     // Share::kSymmetric for a symmetric one (a density sum)
//     static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite,
//                                                          Share::kOpposite};
//     // optional: the terms are exactly 0 for r^2 >= cutoff2, so a full block needs no distance mask
//     static constexpr bool kZeroBeyondCutoff = true;
//     // optional: the input q that weighs each particle's share by the other's value: i takes its terms
//     // times w_j, j its share times w_i (an SPH sum's m_j, with a mass per kind)
//     static constexpr int kWeight = 0;
//     // optional: the input q that is 0 on particles whose pairs among themselves add nothing that the
//     // model reads (wcsph's boundary particles: the rates are 0 there, and no boundary particle moves), so
//     // that the passes may skip such pairs in whole vectors
//     static constexpr int kIdle = 0;
//     // optional: the most homes of a group in block_pass (4 without it): a cell's homes then go in the
//     // fewest groups, as even as can be, each sharing the loads of its candidates' blocks
//     static constexpr int kMostHomes = 9;
//     float cutoff2;                        // the pairs with r^2 < cutoff2 interact
//     float min_r2;                         // optional: and r^2 >= min_r2 (skips coincident pairs)
//     template <class V>
//     void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const;
//   };
//
// operator() returns i's terms of one pair, out[o], from the offset p.dx = x_j - x_i (and dy, dz; its
// minimum image along a periodic axis), its square p.r2 and the inputs of both particles, p.i[q] and p.j[q]
// (a kernel names its q with an enum, as models/sph.cpp's ForceKernel does: p.j[kVx] - p.i[kVx]). It is
// written once, for any V: the engine calls it with SIMD vectors of pairs (one lane a pair) and with float
// for one pair at a time. In it, V supports + - * / (with V or float on either side), Sqrt, Max, Min and
// MulAdd(a, b, c) = a b + c rounded once (a fused multiply-add on every target: use it where the kernel
// multiplies and adds). No branch on a value: a term that holds only in part of the range is written with Max
// or Min, and the engine drops every lane whose pair is outside the cutoff, so a kernel need not be zero
// there. In a home's own row a kernel also sees the particle against itself (p.r2 = 0) and pairs met already:
// those lanes are dropped too, by a select, so a term that is inf or NaN there (1 / p.r2) never reaches a sum
// (forcelab enables no floating-point trap).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/finish.h"
#include "core/particle_set.h"
#include "engine/layer_schedule.h"

namespace forcelab {

// j's share of a pair's output, as a factor of i's (a kernel's kShare).
struct Share {
  static constexpr int kOpposite = -1;   // equal and opposite: a force
  static constexpr int kSymmetric = +1;  // the same on both: a density sum
};

// What a pass (engine::block_pass) calls on the particles besides the kernel, named by its phase: each
// takes a range [begin, end).
template <class WhenFinal = LayerSchedule::NoRange>
struct PassPhases {
  WhenFinal when_final = {};           // once a particle's sums are final, from inside the pass
  const Finish* after_pass = nullptr;  // on every particle once the pass is over (ForceModel::compute's)
};

// One pair as a kernel sees it: the offset x_j - x_i, its square, and the inputs of i and j.
template <class V, int kInputs>
struct Pair {
  V dx, dy, dz, r2;
  std::array<V, kInputs> i, j;
};

// The columns of a pass: positions and inputs read, sums written (each with ParticleSet::kSlack values
// past the particles, which the SIMD blocks may load).
template <int kInputs, int kOutputs>
struct PassColumns {
  const float *x, *y, *z;
  std::array<const float*, kInputs> in;
  std::array<float*, kOutputs> out;
};

// The same in double precision, for a pass's reference (engine::reference_pass).
template <int kInputs, int kOutputs>
struct ReferenceColumns {
  const double *x, *y, *z;
  std::array<const double*, kInputs> in;
  std::array<double*, kOutputs> out;
};

// A state in double precision for a model's reference evaluation (ForceModel::reference_accelerations):
// the positions and velocities widened, and accelerations to fill.
struct ReferenceState {
  std::vector<double> x, y, z, vx, vy, vz, ax, ay, az;
  explicit ReferenceState(const ParticleSet& p)
      : x(wide(p.x, p.size())),
        y(wide(p.y, p.size())),
        z(wide(p.z, p.size())),
        vx(wide(p.vx, p.size())),
        vy(wide(p.vy, p.size())),
        vz(wide(p.vz, p.size())),
        ax(p.size()),
        ay(p.size()),
        az(p.size()) {}
  std::vector<std::array<double, 3>> accelerations() const {
    std::vector<std::array<double, 3>> a(ax.size());
    for (std::size_t i = 0; i < a.size(); ++i) a[i] = {ax[i], ay[i], az[i]};
    return a;
  }

 private:
  static std::vector<double> wide(const Column& v, std::size_t n) {
    return std::vector<double>(v.begin(), v.begin() + std::ptrdiff_t(n));
  }
};

namespace engine {

// The logical block: every target meets the candidates of a range 16 at a time, in 16 / (its lanes)
// vectors, and keeps a particle's sums in 16 lanes added up by one fixed tree, so that each sum sees the
// same operations in the same order on every target (README "SIMD").
constexpr std::uint32_t kBlock = 16;
static_assert(kBlock <= ParticleSet::kSlack);

// Calls f.template operator()<b...>() with the runtime flags as template arguments: a term that a scene
// switches off is another instantiation of the kernel, not a branch per pair.
template <bool... kFlags, class F>
void with_flags(F&& f) {
  f.template operator()<kFlags...>();
}
template <bool... kFlags, class F, class... Rest>
void with_flags(F&& f, bool flag, Rest... rest) {
  if (flag)
    with_flags<kFlags..., true>(f, rest...);
  else
    with_flags<kFlags..., false>(f, rest...);
}

}  // namespace engine
}  // namespace forcelab
