// The pair-loop engine, compiled once per SIMD target: include it after hwy/foreach_target.h in a model's
// source, and call its passes from inside forcelab::HWY_NAMESPACE (README "Writing a model").
//
//   block_pass:   every pair within the cutoff met once, from the earlier of its two cells, in SIMD blocks
//                 of candidates; for a kernel that most candidates meet (sph).
//   listed_pass:  the same pairs one at a time, from the grid's ranges or a Verlet list (PairList); for a
//                 kernel that few candidates meet (a contact law), where blocks would compute mostly
//                 masked lanes.
//   gather_pass:  one-sided, in the blocks of block_pass: each particle of one kind takes the terms of its
//                 neighbours of the other alone (a wall's sums over the fluid), no shares, no schedule.
//   map_particles: a per-particle kernel over a range, a vector at a time.
//
// The first two add each pair's terms to both particles, in a layer schedule (LayerSchedule) that lets no two
// threads write one particle at once and adds every particle's terms in one order for any thread count.
// The same kernel runs on every target with the same operations in the same order, so every target gives
// the same bits: a logical block of engine::kBlock lanes whatever the vector width, sums in those lanes
// added by one fixed tree, masks that select rather than multiply, and a multiply-add fused only where the
// code says MulAdd, which every target rounds once (the build's -ffp-contract=off keeps the compiler from
// fusing anything else).

// Per-target include guard (Highway's pattern): the body is compiled once for each target.
#if defined(FORCELAB_ENGINE_PAIR_LOOP_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FORCELAB_ENGINE_PAIR_LOOP_INL_H_
#undef FORCELAB_ENGINE_PAIR_LOOP_INL_H_
#else
#define FORCELAB_ENGINE_PAIR_LOOP_INL_H_
#endif

#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/columns.h"
#include "core/finish.h"
#include "engine/gather_plan.h"
#include "engine/layer_schedule.h"
#include "engine/pair_kernel.h"
#include "engine/pair_list.h"
#include "grid/uniform_grid.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

// A kernel's V on this target: one vector of pairs, with the arithmetic a kernel writes.
template <class D>
struct Lanes {
  hn::Vec<D> v;
  Lanes() = default;
  Lanes(hn::Vec<D> x) : v(x) {}                    // NOLINT: a vector is Lanes
  explicit Lanes(float c) : v(hn::Set(D(), c)) {}  // a constant in every lane
};

#define FORCELAB_LANES_OPERATOR(op, Op)                     \
  template <class D>                                        \
  HWY_INLINE Lanes<D> operator op(Lanes<D> a, Lanes<D> b) { \
    return hn::Op(a.v, b.v);                                \
  }                                                         \
  template <class D>                                        \
  HWY_INLINE Lanes<D> operator op(Lanes<D> a, float b) {    \
    return hn::Op(a.v, hn::Set(D(), b));                    \
  }                                                         \
  template <class D>                                        \
  HWY_INLINE Lanes<D> operator op(float a, Lanes<D> b) {    \
    return hn::Op(hn::Set(D(), a), b.v);                    \
  }                                                         \
  template <class D, class B>                               \
  HWY_INLINE Lanes<D>& operator op##=(Lanes<D>& a, B b) {   \
    return a = a op b;                                      \
  }
FORCELAB_LANES_OPERATOR(+, Add)
FORCELAB_LANES_OPERATOR(-, Sub)
FORCELAB_LANES_OPERATOR(*, Mul)
FORCELAB_LANES_OPERATOR(/, Div)
#undef FORCELAB_LANES_OPERATOR

template <class D>
HWY_INLINE Lanes<D> operator-(Lanes<D> a) {
  return hn::Neg(a.v);
}
template <class D>
HWY_INLINE Lanes<D> Sqrt(Lanes<D> a) {
  return hn::Sqrt(a.v);
}
template <class D, class B>
HWY_INLINE Lanes<D> Max(Lanes<D> a, B b) {
  return hn::Max(a.v, Lanes<D>(b).v);
}
template <class D, class B>
HWY_INLINE Lanes<D> Min(Lanes<D> a, B b) {
  return hn::Min(a.v, Lanes<D>(b).v);
}
// a <= b ? yes : no, lane by lane (for a per-particle kernel's cases: map_particles).
template <class D, class B, class Y, class N>
HWY_INLINE Lanes<D> IfAtMost(Lanes<D> a, B b, Y yes, N no) {
  return hn::IfThenElse(hn::Le(a.v, Lanes<D>(b).v), Lanes<D>(yes).v, Lanes<D>(no).v);
}

// a * b + c, rounded once on every target: the target's fused multiply-add where it has one, else lane by
// lane with std::fma, which is correctly rounded too (in hardware where the CPU has it, else in software).
// So a kernel may fuse where it likes and every target still gives the same bits.
template <class D, class B, class C>
HWY_INLINE Lanes<D> MulAdd(Lanes<D> a, B b, C c) {
#if HWY_NATIVE_FMA
  return hn::MulAdd(a.v, Lanes<D>(b).v, Lanes<D>(c).v);
#else
  const D d;
  constexpr std::size_t N = hn::MaxLanes(D());
  HWY_ALIGN float x[N], y[N], z[N];
  hn::Store(a.v, d, x), hn::Store(Lanes<D>(b).v, d, y), hn::Store(Lanes<D>(c).v, d, z);
  for (std::size_t l = 0; l < N; ++l) x[l] = std::fma(x[l], y[l], z[l]);
  return hn::Load(d, x);
#endif
}
template <class D, class C>
HWY_INLINE Lanes<D> MulAdd(float a, Lanes<D> b, C c) {
  return MulAdd(b, a, c);
}

// The same for one pair at a time (V = float) and for a double-precision reference (V = double).
template <class T, class = std::enable_if_t<std::is_floating_point_v<T>>>
HWY_INLINE T Sqrt(T a) {
  return std::sqrt(a);
}
template <
    class A, class B, class C,
    class = std::enable_if_t<std::is_arithmetic_v<A> && std::is_arithmetic_v<B> && std::is_arithmetic_v<C>>>
HWY_INLINE std::common_type_t<A, B, C> MulAdd(A a, B b, C c) {
  using T = std::common_type_t<A, B, C>;
  return std::fma(T(a), T(b), T(c));
}
template <class A, class B, class = std::enable_if_t<std::is_arithmetic_v<A> && std::is_arithmetic_v<B>>>
HWY_INLINE std::common_type_t<A, B> Max(A a, B b) {
  using T = std::common_type_t<A, B>;
  return T(a) < T(b) ? T(b) : T(a);
}
template <class A, class B, class = std::enable_if_t<std::is_arithmetic_v<A> && std::is_arithmetic_v<B>>>
HWY_INLINE std::common_type_t<A, B> Min(A a, B b) {
  using T = std::common_type_t<A, B>;
  return T(b) < T(a) ? T(b) : T(a);
}
HWY_INLINE float IfAtMost(float a, float b, float yes, float no) {
  return a <= b ? yes : no;
}

// Exp, Log and Pow for kernels: the same bits on every target and for V = float, since they are built
// only from operations that every target rounds alike (+ - * /, the fused MulAdd, and exact bit and
// integer steps), in one order; for V = double (the reference), the standard library's. Against the
// double-precision functions (tests/kernel_math_test.cpp): Exp and Log within 2 ulp (measured: 0.89 and
// 1.89 at most); Pow(x, y) = Exp(y Log(x)), whose error grows with |y log x|: within 2 + 3 |y log x| ulp.
//   Exp(x): x in [-87, 88]; outside it, the value at the nearer end (e^-87 = 1.6e-38, e^88 = 1.7e38).
//   Log(x): x a positive normal float; any other x gives an unspecified value (never a trap).
//   Pow(x, y): x > 0.
namespace kernel_math {

// x rounded to the nearest integer, ties to even, for |x| < 2^22: by adding and taking away 1.5 2^23.
template <class V>
HWY_INLINE V round_even(V x) {
  return (x + 12582912.0f) - 12582912.0f;
}
// 2^n for an integral n in [-126, 127], built in the exponent's bits.
template <class D>
HWY_INLINE Lanes<D> pow2(Lanes<D> n) {
  const hn::RebindToSigned<D> di;
  return hn::BitCast(D(), hn::ShiftLeft<23>(hn::Add(hn::ConvertTo(di, n.v), hn::Set(di, 127))));
}
HWY_INLINE float pow2(float n) {
  return std::bit_cast<float>((std::int32_t(n) + 127) << 23);
}
// x = m 2^e with m in [1, 2) (x a positive normal float): m and e.
template <class D>
HWY_INLINE void split(Lanes<D> x, Lanes<D>& m, Lanes<D>& e) {
  const hn::RebindToSigned<D> di;
  const auto bits = hn::BitCast(di, x.v);
  e = hn::ConvertTo(D(), hn::Sub(hn::ShiftRight<23>(bits), hn::Set(di, 127)));
  m = hn::BitCast(D(), hn::Or(hn::And(bits, hn::Set(di, 0x7fffff)), hn::Set(di, 0x3f800000)));
}
HWY_INLINE void split(float x, float& m, float& e) {
  const std::int32_t bits = std::bit_cast<std::int32_t>(x);
  e = float((bits >> 23) - 127);
  m = std::bit_cast<float>((bits & 0x7fffff) | 0x3f800000);
}
template <class D>
HWY_INLINE Lanes<D> if_above(Lanes<D> a, float b, Lanes<D> yes, Lanes<D> no) {
  return hn::IfThenElse(hn::Gt(a.v, hn::Set(D(), b)), yes.v, no.v);
}
HWY_INLINE float if_above(float a, float b, float yes, float no) {
  return a > b ? yes : no;
}

// ln 2 in two parts, the first with 16 bits, so that n ln2_hi is exact for |n| <= 256.
constexpr float kLn2Hi = 0.693145751953125f, kLn2Lo = 1.428606765330187e-6f;

template <class V>
HWY_INLINE V exp(V x) {
  x = Min(Max(x, -87.0f), 88.0f);
  const V n = round_even(x * 1.44269504088896341f);       // x / ln 2, rounded
  const V r = MulAdd(n, -kLn2Lo, MulAdd(n, -kLn2Hi, x));  // x - n ln 2, |r| <= ln 2 / 2
  // e^r by its Taylor series to r^7 (the next term at most 5e-9 of it)
  V p = MulAdd(r, 1.0f / 5040.0f, 1.0f / 720.0f);
  p = MulAdd(p, r, 1.0f / 120.0f), p = MulAdd(p, r, 1.0f / 24.0f), p = MulAdd(p, r, 1.0f / 6.0f);
  p = MulAdd(p, r, 0.5f), p = MulAdd(p, r, 1.0f), p = MulAdd(p, r, 1.0f);
  return p * pow2(n);
}

template <class V>
HWY_INLINE V log(V x) {
  V m, e;
  split(x, m, e);
  // m in [sqrt(1/2), sqrt(2)): halved above sqrt(2)
  const V big = if_above(m, 1.41421356f, V(1.0f), V(0.0f));
  m = m * (1.0f - 0.5f * big), e = e + big;
  // log m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.172: its series to s^11 (the next term at most
  // 1e-10 of it)
  const V s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  V q = MulAdd(s2, 2.0f / 11.0f, 2.0f / 9.0f);
  q = MulAdd(q, s2, 2.0f / 7.0f), q = MulAdd(q, s2, 2.0f / 5.0f), q = MulAdd(q, s2, 2.0f / 3.0f);
  const V log_m = MulAdd(q * s2, s, 2.0f * s);
  return MulAdd(e, kLn2Hi, MulAdd(e, kLn2Lo, log_m));
}

}  // namespace kernel_math

template <class D>
HWY_INLINE Lanes<D> Exp(Lanes<D> x) {
  return kernel_math::exp(x);
}
template <class D>
HWY_INLINE Lanes<D> Log(Lanes<D> x) {
  return kernel_math::log(x);
}
template <class D, class B>
HWY_INLINE Lanes<D> Pow(Lanes<D> x, B y) {
  return kernel_math::exp(Lanes<D>(y) * kernel_math::log(x));
}
HWY_INLINE float Exp(float x) {
  return kernel_math::exp(x);
}
HWY_INLINE float Log(float x) {
  return kernel_math::log(x);
}
HWY_INLINE float Pow(float x, float y) {
  return kernel_math::exp(y * kernel_math::log(x));
}
HWY_INLINE double Exp(double x) {
  return std::exp(x);
}
HWY_INLINE double Log(double x) {
  return std::log(x);
}
HWY_INLINE double Pow(double x, double y) {
  return std::pow(x, y);
}

namespace engine {

using forcelab::engine::kBlock;
// The most particles of a cell that share a block's loads (a group of homes), chosen for speed and the same
// on every target, since the lanes of a home's sums follow it: a group's own row starts past its first
// home. Measured for sph: with AVX-512 its passes 1.14 to 1.25x faster with 4 than with 2, 8 no faster than
// 4; with AVX2 the step 1.05x faster with 4 than with 2.
constexpr int kHomes = 4;
using forcelab::engine::with_flags;

// Whether the kernel also returns the pair's potential energy (a third argument, V& energy): the passes
// hand it a scratch that the compiler drops, and pair_energy sums it.
template <class Kernel, class V>
constexpr bool kHasEnergy = requires(const Kernel& k, const Pair<V, Kernel::kInputs>& p,
                                     std::array<V, Kernel::kOutputs>& out, V& u) {
  k(p, out, u);
};

// The kernel's terms of one pair, its energy (if it has one) left out.
template <class Kernel, class V>
HWY_INLINE void terms(const Kernel& kernel, const Pair<V, Kernel::kInputs>& p,
                      std::array<V, Kernel::kOutputs>& out) {
  if constexpr (kHasEnergy<Kernel, V>) {
    V unused;
    kernel(p, out, unused);
  } else {
    kernel(p, out);
  }
}

// The input that weighs each particle's share of a pair by the other particle's value (kWeight: i takes
// its terms times w_j, j its share times w_i, as an SPH sum takes m_j), or -1 for a kernel without one.
template <class Kernel>
constexpr int weight_input() {
  if constexpr (requires { Kernel::kWeight; })
    return Kernel::kWeight;
  else
    return -1;
}

// The input that is 0 on the particles whose pairs among themselves add nothing the model reads
// (kIdle), or -1 for a kernel without one.
template <class Kernel>
constexpr int idle_input() {
  if constexpr (requires { Kernel::kIdle; })
    return Kernel::kIdle;
  else
    return -1;
}

// Whether the kernel skips pairs closer than its min_r2.
template <class Kernel>
constexpr bool kHasMinR2 = requires(const Kernel& k) {
  k.min_r2;
};

// Whether the kernel's terms are exactly 0 for r^2 >= cutoff2 (kZeroBeyondCutoff), so that a block whose
// lanes are all candidates needs no mask by distance.
template <class Kernel>
constexpr bool zero_beyond_cutoff() {
  if constexpr (requires { Kernel::kZeroBeyondCutoff; })
    return Kernel::kZeroBeyondCutoff;
  else
    return false;
}

// Whether the pair at r2 interacts: within the cutoff, and not closer than min_r2 where the kernel has one.
template <class Kernel>
HWY_INLINE bool interacts(const Kernel& kernel, float r2) {
  if constexpr (kHasMinR2<Kernel>)
    return r2 < kernel.cutoff2 && r2 >= kernel.min_r2;
  else
    return r2 < kernel.cutoff2;
}

// The sum of kBlock lanes, in kVectors vectors of N, by the fixed tree of halves (lane l + lane l + w, w =
// 8, 4, 2, 1), on every target: the vectors' halves while w >= N, then within the vector by swapping its
// halves, its 128-bit blocks' halves and their pairs, so that lane 0 takes the same additions of the same
// operands on every target (each exact in either order).
template <std::uint32_t kVectors, class D>
HWY_INLINE float tree_sum(D d, hn::Vec<D>* v) {
  constexpr std::size_t N = hn::MaxLanes(D());
  for (std::uint32_t w = kVectors / 2; w > 0; w /= 2)
    for (std::uint32_t s = 0; s < w; ++s) v[s] = hn::Add(v[s], v[s + w]);
  auto x = v[0];
  if constexpr (N == 16) x = hn::Add(x, ConcatUpperUpper(d, x, x));  // found by ADL: not on every target
  if constexpr (N >= 8) x = hn::Add(x, SwapAdjacentBlocks(x));
  if constexpr (N >= 4) x = hn::Add(x, Shuffle1032(x)), x = hn::Add(x, Shuffle2301(x));
  return hn::GetLane(x);
}

// The forward ranges of one home cell from a particle on (UniformGrid::for_each_forward_range).
struct Ranges {
  std::uint32_t begin[UniformGrid::kMaxForwardRanges], end[UniformGrid::kMaxForwardRanges];
  int count = 0;
};

// The minimum image of offsets along a periodic axis of length L: d - L round(d / L) in vectors (3
// operations, where Periodic::image's compares and selects take 6), d - L or d + L beyond L/2 one at a time.
// The two give the same bits wherever a pair can interact: there the product L round(d/L) is L, -L or 0,
// exact, so each is d less one exact value, rounded once.
template <class D>
HWY_INLINE Lanes<D> image(Lanes<D> d, float inverse, float length) {
  const D t;
  return hn::NegMulAdd(hn::Set(t, length), hn::Round(hn::Mul(d.v, hn::Set(t, inverse))), d.v);
}
HWY_INLINE float image(float d, float, float length) {
  return d > 0.5f * length ? d - length : d < -0.5f * length ? d + length : d;
}
// p's offsets taken to their minimum images along the periodic axes of w (a branch per axis, the same for
// every pair of the pass).
template <class V, int kIn>
HWY_INLINE void to_image(const Periodic& w, Pair<V, kIn>& p) {
  if (w.axes[0]) p.dx = image(p.dx, w.inverse[0], w.length[0]);
  if (w.axes[1]) p.dy = image(p.dy, w.inverse[1], w.length[1]);
  if (w.axes[2]) p.dz = image(p.dz, w.inverse[2], w.length[2]);
}

HWY_INLINE Ranges forward_ranges(const UniformGrid& grid, std::uint32_t c, std::uint32_t from) {
  Ranges r;
  grid.for_each_forward_range(c, from, [&](std::uint32_t b, std::uint32_t e) {
    r.begin[r.count] = b, r.end[r.count] = e, ++r.count;
  });
  return r;
}

// On a rank's grid (a run over the ranks of an mpirun), the ghosts' positions and inputs brought up to date
// from their owners before a pass reads them (grid/halo.h), so that no model needs a line for it. The
// columns are the caller's; the pass only reads them, the refresh writes only the ghosts' entries.
template <int kIn, int kOut>
void refresh_ghosts(const UniformGrid& grid, const PassColumns<kIn, kOut>& c) {
  const Halo* halo = grid.halo();
  if (!halo) return;
  std::array<float*, 3 + kIn> columns;
  columns[0] = const_cast<float*>(c.x), columns[1] = const_cast<float*>(c.y),
  columns[2] = const_cast<float*>(c.z);
  for (int q = 0; q < kIn; ++q) columns[std::size_t(3 + q)] = const_cast<float*>(c.in[std::size_t(q)]);
  halo->refresh(columns);
}

// Homes a .. a + K - 1 of one cell against the candidates [begin, end) of one of their ranges, kBlock at
// a time: the homes' terms summed lane by lane into acc and, with kShares, the candidates' shares added to
// their columns with a masked store (lanes past the range may be particles another thread writes). In the
// homes' own row (kOwnRow), which starts at a + 1, home a + k meets only the lanes past itself. idle: every
// home is idle (kIdle), so a vector of idle candidates is skipped.
template <int K, bool kOwnRow, bool kPeriodic, bool kShares, class Kernel, class D, class Acc>
HWY_INLINE void block_range(const Kernel& kernel, const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c,
                            const Periodic& w, std::uint32_t begin, std::uint32_t end, std::uint32_t a,
                            const Lanes<D>* hx, const Lanes<D>* hy, const Lanes<D>* hz,
                            const std::array<Lanes<D>, Kernel::kInputs>* hin, bool idle, Acc& acc) {
  constexpr int kIn = Kernel::kInputs, kOut = Kernel::kOutputs;
  const D d;
  const hn::RebindToSigned<D> di;
  constexpr std::uint32_t N = std::uint32_t(hn::MaxLanes(D()));
  const auto cutoff2 = hn::Set(d, kernel.cutoff2);
  // The vector of lanes [l0, l0 + N) of the block at j0, which holds `lanes` candidates; kFull: all N lanes
  // are candidates (no mask for the range, and a plain store).
  auto vector_at = [&]<bool kFull>(std::uint32_t j0, std::uint32_t l0, std::uint32_t lanes) HWY_ATTR {
    const std::size_t j = std::size_t(j0) + l0;
    if constexpr (constexpr int q = idle_input<Kernel>(); q >= 0)
      if (idle && hn::AllTrue(d, hn::Eq(hn::LoadU(d, c.in[std::size_t(q)] + j), hn::Zero(d)))) return;
    const auto in_range = kFull ? hn::FirstN(d, N) : hn::FirstN(d, lanes - l0);
    const Lanes<D> jx = hn::LoadU(d, c.x + j), jy = hn::LoadU(d, c.y + j), jz = hn::LoadU(d, c.z + j);
    std::array<Lanes<D>, kIn> jin;
    for (int q = 0; q < kIn; ++q) jin[std::size_t(q)] = hn::LoadU(d, c.in[std::size_t(q)] + j);
    // The candidates' sums, each home's share added in turn: so they see the same operations however many
    // homes share the block.
    hn::Vec<D> share[kOut];
    if constexpr (kShares)
      for (int o = 0; o < kOut; ++o) share[o] = hn::LoadU(d, c.out[std::size_t(o)] + j);
    for (int k = 0; k < K; ++k) {
      Pair<Lanes<D>, kIn> p;
      p.dx = jx - hx[k], p.dy = jy - hy[k], p.dz = jz - hz[k];
      if constexpr (kPeriodic) to_image(w, p);
      p.r2 = MulAdd(p.dz, p.dz, MulAdd(p.dy, p.dy, p.dx * p.dx));
      // A vector with no pair of this home within the cutoff would add only zeros, which change no sum.
      const auto within = hn::Lt(p.r2.v, cutoff2);
      if (hn::AllFalse(d, within)) continue;
      p.i = hin[k];
      p.j = jin;
      std::array<Lanes<D>, kOut> out;
      terms(kernel, p, out);
      // The lanes that are not pairs of this home within the cutoff are dropped: by the range's mask in a
      // partial vector, by distance unless the kernel is 0 there, and in the homes' own row, where home
      // a + k meets only the lanes past itself.
      constexpr bool kByDistance = !zero_beyond_cutoff<Kernel>() || kHasMinR2<Kernel>;
      const std::uint32_t home = a + std::uint32_t(k);
      const bool own = kOwnRow && k > 0 && j0 <= home;
      if (!kFull || kByDistance || own) {
        auto mask = in_range;
        if constexpr (kByDistance) mask = hn::And(mask, within);
        if constexpr (kHasMinR2<Kernel>) mask = hn::And(mask, hn::Ge(p.r2.v, hn::Set(d, kernel.min_r2)));
        if (own)
          mask = hn::And(mask, hn::RebindMask(d, hn::Gt(hn::Iota(di, std::int32_t(l0)),
                                                        hn::Set(di, std::int32_t(home - j0)))));
        for (auto& term : out) term.v = hn::IfThenElseZero(mask, term.v);
      }
      for (int o = 0; o < kOut; ++o) {
        auto v = out[std::size_t(o)].v, u = v;  // i's term and j's share
        if constexpr (constexpr int q = weight_input<Kernel>(); q >= 0)
          u = hn::Mul(v, hin[k][std::size_t(q)].v), v = hn::Mul(v, jin[std::size_t(q)].v);
        auto& sum = acc[k][o][l0 / N];
        sum = hn::Add(sum, v);
        if constexpr (kShares)
          share[o] = Kernel::kShare[std::size_t(o)] > 0 ? hn::Add(share[o], u) : hn::Sub(share[o], u);
      }
    }
    if constexpr (kShares)
      for (int o = 0; o < kOut; ++o) {
        float* column = c.out[std::size_t(o)] + j;
        if constexpr (kFull)
          hn::StoreU(share[o], d, column);
        else
          hn::BlendedStore(share[o], in_range, d, column);
      }
  };
  for (std::uint32_t j0 = begin; j0 < end; j0 += kBlock) {
    const std::uint32_t lanes = end - j0;
    // Vectors wholly past the range would add only zeros to the homes' sums, which change none of them.
    for (std::uint32_t l0 = 0; l0 < kBlock && l0 < lanes; l0 += N)
      if (lanes - l0 >= N)
        vector_at.template operator()<true>(j0, l0, lanes);
      else
        vector_at.template operator()<false>(j0, l0, lanes);
  }
}

// Homes a .. a + K - 1 of a block: their positions and inputs in every lane, and their sums lane by lane.
template <int K, class Kernel>
struct BlockHomes {
  using D = hn::CappedTag<float, kBlock>;
  static constexpr int kIn = Kernel::kInputs, kOut = Kernel::kOutputs;
  static constexpr std::uint32_t N = std::uint32_t(hn::MaxLanes(D())), kVectors = kBlock / N;
  Lanes<D> x[K], y[K], z[K];
  std::array<Lanes<D>, kIn> in[K];
  hn::Vec<D> acc[K][kOut][kVectors];
  bool idle = idle_input<Kernel>() >= 0;  // every home idle (kIdle)

  HWY_INLINE BlockHomes(const PassColumns<kIn, kOut>& c, std::uint32_t a) {
    for (int k = 0; k < K; ++k) {
      const std::uint32_t i = a + std::uint32_t(k);
      x[k] = Lanes<D>(c.x[i]), y[k] = Lanes<D>(c.y[i]), z[k] = Lanes<D>(c.z[i]);
      for (int q = 0; q < kIn; ++q) in[k][std::size_t(q)] = Lanes<D>(c.in[std::size_t(q)][i]);
      if constexpr (constexpr int q = idle_input<Kernel>(); q >= 0)
        idle = idle && c.in[std::size_t(q)][i] == 0.0f;
      for (int o = 0; o < kOut; ++o)
        for (std::uint32_t s = 0; s < kVectors; ++s) acc[k][o][s] = hn::Zero(D());
    }
  }
  // The homes against the candidates [begin, end) (block_range).
  template <bool kOwnRow, bool kPeriodic, bool kShares>
  HWY_INLINE void meet(const Kernel& kernel, const PassColumns<kIn, kOut>& c, const Periodic& w,
                       std::uint32_t begin, std::uint32_t end, std::uint32_t a) {
    block_range<K, kOwnRow, kPeriodic, kShares>(kernel, c, w, begin, end, a, x, y, z, in, idle, acc);
  }
  // Each home's sums, its lanes added by the fixed tree, added to its out columns (kAdd) or put there.
  template <bool kAdd>
  HWY_INLINE void store(const PassColumns<kIn, kOut>& c, std::uint32_t a) {
    for (int k = 0; k < K; ++k)
      for (int o = 0; o < kOut; ++o) {
        float& sum = c.out[std::size_t(o)][a + std::uint32_t(k)];
        const float total = tree_sum<kVectors>(D(), acc[k][o]);
        sum = kAdd ? sum + total : total;
      }
  }
};

// Homes a .. a + K - 1 of cell `cell` against all their forward ranges, then their sums added to them.
template <int K, bool kPeriodic, class Kernel>
HWY_NOINLINE void block_homes(const Kernel& kernel, const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c,
                              const Periodic& w, const Ranges& r, std::uint32_t a) {
  BlockHomes<K, Kernel> homes(c, a);
  homes.template meet<true, kPeriodic, true>(kernel, c, w, r.begin[0], r.end[0], a);
  for (int q = 1; q < r.count; ++q)
    homes.template meet<false, kPeriodic, true>(kernel, c, w, r.begin[q], r.end[q], a);
  homes.template store<true>(c, a);
}

// The most homes of a group: kHomes, or the kernel's kMostHomes (engine/pair_kernel.h), with which a cell's
// homes go in the fewest groups, as even as can be: 9 homes in one group, not 4, 4 and 1. A group's size
// changes the lanes of its homes' sums, so the grouping is a kernel's, the same on every target.
template <class Kernel>
constexpr int most_homes() {
  if constexpr (requires { Kernel::kMostHomes; })
    return Kernel::kMostHomes;
  else
    return kHomes;
}
// The size of the next group of a cell's `left` homes: kHomes at a time without the kernel's kMostHomes.
template <class Kernel>
HWY_INLINE std::uint32_t group_size(std::uint32_t left) {
  constexpr auto kMost = std::uint32_t(most_homes<Kernel>());
  if constexpr (!requires { Kernel::kMostHomes; }) return std::min(left, kMost);
  const std::uint32_t groups = (left + kMost - 1) / kMost;
  return (left + groups - 1) / groups;
}

// Calls f.template operator()<K>() for the runtime count in [1, kMost].
template <int kMost, class F>
HWY_INLINE void with_homes(std::uint32_t count, F&& f) {
  if constexpr (kMost > 1)
    if (count < std::uint32_t(kMost)) return with_homes<kMost - 1>(count, f);
  f.template operator()<kMost>();
}

// Every pair of particles closer than the kernel's cutoff, once: the out columns are cleared and receive
// the kernel's terms of every pair on both particles, i's and j's (kShare times i's). Each cell's
// particles go in groups of up to kHomes (or the kernel's kMostHomes) against their forward ranges, sharing
// each block's loads. Then the phases (PassPhases): when_final(begin, end) once on every particle, as soon
// as no pair adds to its sums any more (from inside the pass: it must not write what the pass reads, the
// positions and inputs, nor the out columns of particles other than its own; it may write their out
// columns and any other column); after_pass, if given, once after the pass, on every particle in chunks (a
// block loads up to kBlock - 1 lanes past its range, which may be particles another thread has passed to
// when_final). Requires the grid built on these positions. On a periodic grid each offset is taken to its
// minimum image (another instantiation of the blocks: the pass over a grid that does not wrap has no such
// step).
template <class Kernel, class WhenFinal = LayerSchedule::NoRange>
void block_pass(const UniformGrid& grid, LayerSchedule& schedule, const Kernel& kernel,
                const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c, std::size_t n,
                const PassPhases<WhenFinal>& phases = {}) {
  refresh_ghosts(grid, c);
  auto clear = [&](std::uint32_t begin, std::uint32_t end) {
    for (float* column : c.out) zero_range(begin, end, column);
  };
  const Periodic& w = grid.periodic();
  with_flags(
      [&]<bool kPeriodic>() {
        schedule.for_each_cell_in_layers(
            grid,
            [&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
              constexpr int kMost = most_homes<Kernel>();
              for (std::uint32_t a = begin, k; a < end; a += k) {
                k = group_size<Kernel>(end - a);
                Ranges r = forward_ranges(grid, cell, a + 1);
                with_homes<kMost>(k, [&]<int K>() { block_homes<K, kPeriodic>(kernel, c, w, r, a); });
              }
            },
            clear, phases.when_final);
      },
      w.any());
  if (phases.after_pass) finish_in_chunks(n, *phases.after_pass);
}

// f(in, out) on each particle of [begin, end), a vector of N at a time: a per-particle kernel, written once
// for any V as a pair kernel is (std::array<V, kIn> in, std::array<V, kOut>& out), with the same bits on
// every target, since each lane is computed on its own. The lanes past end are computed but not stored;
// on AVX2 and AVX-512 the last vector loads them masked, so that no particle past end is read (f may write
// its in columns in place while another thread maps the next range); on the other targets they are read
// (the columns' slack, or the next range) and dropped.
template <int kIn, int kOut, class F>
HWY_INLINE void map_particles(std::uint32_t begin, std::uint32_t end, const std::array<const float*, kIn>& in,
                              const std::array<float*, kOut>& out, const F& f) {
  using D = hn::CappedTag<float, kBlock>;
  const D d;
  constexpr std::uint32_t N = std::uint32_t(hn::MaxLanes(D()));
  for (std::uint32_t j = begin; j < end; j += N) {
    const auto mask = hn::FirstN(d, end - j);
    const bool whole = end - j >= N;
    std::array<Lanes<D>, kIn> x;
    for (int q = 0; q < kIn; ++q) {
      const float* from = in[std::size_t(q)] + j;
#if HWY_TARGET <= HWY_AVX2  // below AVX2, Highway 1.0's MaskedLoad is an aligned load
      x[std::size_t(q)] = whole ? hn::LoadU(d, from) : hn::MaskedLoad(mask, d, from);
#else
      x[std::size_t(q)] = hn::LoadU(d, from);
#endif
    }
    std::array<Lanes<D>, kOut> y;
    f(x, y);
    for (int o = 0; o < kOut; ++o) {
      float* to = out[std::size_t(o)] + j;
      if (whole)
        hn::StoreU(y[std::size_t(o)].v, d, to);
      else
        hn::BlendedStore(y[std::size_t(o)].v, mask, d, to);
    }
  }
}

// Homes a .. a + K - 1 of a cell against its gathered candidates g (gather_pass), their sums put in their
// out columns.
template <int K, bool kPeriodic, class Kernel>
HWY_NOINLINE void gather_homes(const Kernel& kernel, const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c,
                               const Periodic& w, const PassColumns<Kernel::kInputs, Kernel::kOutputs>& g,
                               std::uint32_t count, std::uint32_t a) {
  BlockHomes<K, Kernel> homes(c, a);
  homes.template meet<false, kPeriodic, false>(kernel, g, w, 0, count, a);
  homes.template store<false>(c, a);
}

// For up to 8 lanes: the kept lanes of each mask first, in order, 4 bits a lane's index (Highway 1.0's
// Compress keeps its table in a local array, which GCC copies to the stack at every call).
inline constexpr auto kKeptFirst = [] {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t m = 0; m < 256; ++m)
    for (std::uint32_t l = 0, k = 0; l < 8; ++l)
      if (m >> l & 1) t[m] |= l << (4 * k++);
  return t;
}();

// What moves the lanes of a vector where keep is true to its first lanes, in order (the lanes past them
// are any of its lanes): one permutation for every column of a block.
template <class D>
HWY_INLINE auto kept_first(D d, hn::Mask<D> keep) {
  if constexpr (hn::MaxLanes(D()) > 8) {
    return [keep](hn::Vec<D> v) HWY_ATTR { return hn::Compress(v, keep); };
  } else {
    const hn::RebindToUnsigned<D> du;
    std::uint8_t bits[8] = {};
    hn::StoreMaskBits(d, keep, bits);
    const auto packed = hn::Set(du, kKeptFirst[bits[0]]);
    const auto lane = hn::And(hn::Shr(packed, hn::ShiftLeft<2>(hn::Iota(du, 0))), hn::Set(du, 7u));
    const auto index = hn::IndicesFromVec(d, hn::BitCast(hn::RebindToSigned<D>(), lane));
    return [index](hn::Vec<D> v) HWY_ATTR { return hn::TableLookupLanes(v, index); };
  }
}

// One thread's candidates of a cell in reach of its homes, packed (gather_pass): positions and inputs, with
// kBlock values of slack past them, which the blocks load.
template <int kIn>
struct Gathered {
  std::vector<float> x, y, z;
  std::array<std::vector<float>, kIn> in;
  std::uint32_t count = 0;

  // The candidates of runs [r0, r1) of the plan whose distance to the box [lo, hi] is under the cutoff, in
  // their order. The box holds the homes, so that each dropped candidate is beyond the cutoff of all of
  // them: its distance to the box is computed with the operations of a pair's r^2, each rounded up no
  // further than the pair's (rounding is monotonic), so it is no more than any home's r^2. On a periodic
  // grid every candidate is kept.
  template <bool kPeriodic, int kOut>
  HWY_INLINE void gather(const PassColumns<kIn, kOut>& c, const GatherPlan& plan, std::uint32_t r0,
                         std::uint32_t r1, const Vec3f& lo, const Vec3f& hi, float cutoff2) {
    using D = hn::CappedTag<float, kBlock>;
    const D d;
    constexpr std::uint32_t N = std::uint32_t(hn::MaxLanes(D()));
    std::size_t most = 0;
    for (std::uint32_t r = r0; r < r1; ++r) most += plan.end()[r] - plan.begin()[r];
    if (x.size() < most + kBlock)
      for (auto* v : {&x, &y, &z}) v->resize(2 * most + kBlock);
    for (auto& v : in)
      if (v.size() < x.size()) v.resize(x.size());
    const auto lx = hn::Set(d, lo[0]), ly = hn::Set(d, lo[1]), lz = hn::Set(d, lo[2]), ux = hn::Set(d, hi[0]),
               uy = hn::Set(d, hi[1]), uz = hn::Set(d, hi[2]), cut = hn::Set(d, cutoff2);
    count = 0;
    for (std::uint32_t r = r0; r < r1; ++r)
      for (std::uint32_t j = plan.begin()[r], e = plan.end()[r]; j < e; j += N) {
        const auto jx = hn::LoadU(d, c.x + j), jy = hn::LoadU(d, c.y + j), jz = hn::LoadU(d, c.z + j);
        auto keep = hn::FirstN(d, e - j);
        if constexpr (!kPeriodic) {
          const auto zero = hn::Zero(d);
          const auto ex = hn::Max(hn::Max(hn::Sub(lx, jx), hn::Sub(jx, ux)), zero),
                     ey = hn::Max(hn::Max(hn::Sub(ly, jy), hn::Sub(jy, uy)), zero),
                     ez = hn::Max(hn::Max(hn::Sub(lz, jz), hn::Sub(jz, uz)), zero);
          keep = hn::And(keep, hn::Lt(hn::MulAdd(ez, ez, hn::MulAdd(ey, ey, hn::Mul(ex, ex))), cut));
        }
        // Packed in a register and stored whole (a packing store to memory is microcoded on some CPUs):
        // the lanes past the kept ones land in the slack.
        const auto pack = kept_first(d, keep);
        hn::StoreU(pack(jx), d, x.data() + count);
        hn::StoreU(pack(jy), d, y.data() + count);
        hn::StoreU(pack(jz), d, z.data() + count);
        for (int q = 0; q < kIn; ++q)
          hn::StoreU(pack(hn::LoadU(d, c.in[std::size_t(q)] + j)), d, in[std::size_t(q)].data() + count);
        count += std::uint32_t(hn::CountTrue(d, keep));
      }
  }
};

// A one-sided pass, for a kernel whose terms matter on one class of particle and come from the other
// alone (a wall's sums over its fluid neighbours), on the plan of the grid's cells (GatherPlan, made for
// this build of the grid): in each of the plan's cells, the candidates of its runs within the cutoff of the
// homes' box are packed (Gathered: in BM_Walls 56 of a planned cell's 166, once for its 21 homes rather
// than tested by each of their groups), the homes take their terms, and their sums are put in the out
// columns (no other particle's are written). when_final comes on up to 16 of a thread's ranges of homes
// at a time, consecutive ranges joined: called on each range as it was done, it ran vectors of lanes
// half used on sums just stored, and took a third of the walls' pass (wcsph's Pow). The plan's alone
// homes are not visited. The candidates' shares are not computed, so each pair costs one evaluation on
// one side. Each home's sums come from its own candidates in one order, the same for any thread count,
// and in the logical blocks of block_pass, the same on every target. No home may be a candidate.
template <class Kernel>
void gather_pass(const UniformGrid& grid, const Kernel& kernel,
                 const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c, const GatherPlan& plan,
                 const Finish& when_final) {
  refresh_ghosts(grid, c);
  const Periodic& w = grid.periodic();
  const auto count = std::int64_t(plan.cells().size());
  constexpr int kIn = Kernel::kInputs;
  with_flags(
      [&]<bool kPeriodic>() {
#pragma omp parallel
        {
          Gathered<kIn> g;
          std::array<GatherPlan::Range, 16> done;  // the thread's homes whose finish is to come
          std::size_t pending = 0;
          auto flush = [&] {
            for (std::size_t k = 0; k < pending; ++k) when_final(done[k][0], done[k][1]);
            pending = 0;
          };
#pragma omp for schedule(dynamic, 16) nowait
          for (std::int64_t q = 0; q < count; ++q) {
            const GatherPlan::Cell& cell = plan.cells()[std::size_t(q)];
            const GatherPlan::Range *first = plan.homes().data() + cell.homes,
                                    *stop = plan.homes().data() + plan.homes_end(std::size_t(q));
            constexpr float kInf = std::numeric_limits<float>::infinity();
            Vec3f lo = {kInf, kInf, kInf}, hi = {-kInf, -kInf, -kInf};
            for (const GatherPlan::Range* h = first; h < stop; ++h)
              for (std::uint32_t i = (*h)[0]; i < (*h)[1]; ++i) {
                lo = {std::min(lo[0], c.x[i]), std::min(lo[1], c.y[i]), std::min(lo[2], c.z[i])};
                hi = {std::max(hi[0], c.x[i]), std::max(hi[1], c.y[i]), std::max(hi[2], c.z[i])};
              }
            g.template gather<kPeriodic>(c, plan, cell.runs, plan.runs_end(std::size_t(q)), lo, hi,
                                         kernel.cutoff2);
            PassColumns<kIn, Kernel::kOutputs> gc{g.x.data(), g.y.data(), g.z.data(), {}, c.out};
            for (int i = 0; i < kIn; ++i) gc.in[std::size_t(i)] = g.in[std::size_t(i)].data();
            for (const GatherPlan::Range* h = first; h < stop; ++h) {
              const auto [homes, end] = *h;
              for (std::uint32_t a = homes; a < end; a += kHomes)
                with_homes<kHomes>(
                    end - a, [&]<int K>() { gather_homes<K, kPeriodic>(kernel, c, w, gc, g.count, a); });
              if (pending > 0 && done[pending - 1][1] == homes) {
                done[pending - 1][1] = end;  // the homes before run on into these
              } else {
                if (pending == done.size()) flush();
                done[pending++] = {homes, end};
              }
            }
          }
          flush();
        }
      },
      w.any());
}

// One home particle i of a listed pass: its position and inputs, its sums, and each pair it meets, whose
// share goes to the columns `to` (the out columns for a j of i's layer, the sums from below for one of the
// next) and, when listing, j to the list if within its reach.
template <class Kernel, bool kListing, bool kPeriodic>
struct ListedHome {
  static constexpr int kIn = Kernel::kInputs, kOut = Kernel::kOutputs;
  const Kernel& kernel;
  const PassColumns<kIn, kOut>& c;
  const Periodic& w;
  const float listed2, xi, yi, zi;
  Pair<float, kIn> p;
  std::array<float, kOut> sum{};

  HWY_INLINE ListedHome(const Kernel& k, const PassColumns<kIn, kOut>& columns, const Periodic& periodic,
                        float reach2, std::uint32_t i)
      : kernel(k), c(columns), w(periodic), listed2(reach2), xi(c.x[i]), yi(c.y[i]), zi(c.z[i]) {
    for (int q = 0; q < kIn; ++q) p.i[std::size_t(q)] = c.in[std::size_t(q)][i];
  }
  HWY_INLINE void meet(std::uint32_t j, const std::array<float*, kOut>& to,
                       std::vector<std::uint32_t>* listing) {
    p.dx = c.x[j] - xi, p.dy = c.y[j] - yi, p.dz = c.z[j] - zi;
    if constexpr (kPeriodic) to_image(w, p);
    p.r2 = MulAdd(p.dz, p.dz, MulAdd(p.dy, p.dy, p.dx * p.dx));
    if constexpr (kListing)
      if (p.r2 < listed2) listing->push_back(j);
    if (!interacts(kernel, p.r2)) return;
    for (int q = 0; q < kIn; ++q) p.j[std::size_t(q)] = c.in[std::size_t(q)][j];
    std::array<float, kOut> out;
    terms(kernel, p, out);
    for (int o = 0; o < kOut; ++o) {
      float v = out[std::size_t(o)], u = v;  // i's term and j's share
      if constexpr (constexpr int q = weight_input<Kernel>(); q >= 0)
        u = v * p.i[std::size_t(q)], v = v * p.j[std::size_t(q)];
      sum[std::size_t(o)] += v;
      if (Kernel::kShare[std::size_t(o)] > 0)  // a constant: the branch folds away
        to[std::size_t(o)][j] += u;
      else
        to[std::size_t(o)][j] -= u;
    }
  }
  HWY_INLINE void add_to(std::uint32_t i) const {
    for (int o = 0; o < kOut; ++o) c.out[std::size_t(o)][i] += sum[std::size_t(o)];
  }
};

// The same pairs as block_pass, met one at a time from the source `list` chose, for a kernel that few
// candidates meet. The visit of a layer of cells adds its pairs within the layer to the out columns and
// those with the next layer to that layer's own sums (list.below), which the layer's last step adds in;
// so no two visits write the same value and the layers go to the threads in any order
// (LayerSchedule::for_each_layer_apart). when_final (its only phase) is called on each layer once its sums
// are final. Per candidate: its position loaded and r^2 compared; per pair met: the kernel once, in float.
template <PairList::Source kFrom, bool kPeriodic, class Kernel>
void listed_pass(const UniformGrid& grid, PairList& list, const Kernel& kernel,
                 const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c, std::size_t n,
                 const Finish& when_final) {
  constexpr int kOut = Kernel::kOutputs;
  constexpr bool kListing = kFrom == PairList::Source::kRangesListed;
  refresh_ghosts(grid, c);
  const float listed2 = list.reach() * list.reach();
  list.below.resize(std::size_t(kOut));
  std::array<float*, kOut> below;
  for (int o = 0; o < kOut; ++o) {
    list.below[std::size_t(o)].resize(n);
    below[std::size_t(o)] = list.below[std::size_t(o)].data();
  }
  // A visit clears what it is about to write: its layer's sums, and the next layer's sums from below (and
  // layer 0's where nothing writes them, so that every last step adds the same way).
  const bool wraps = grid.periodic().axes[2];
  auto clear = [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_begin,
                   std::uint32_t next_end) {
    for (int o = 0; o < kOut; ++o) {
      zero_range(begin, end, c.out[std::size_t(o)]);
      zero_range(z == 0 && !wraps ? begin : next_begin, next_end, below[std::size_t(o)]);
    }
  };
  auto last = [&](std::uint32_t begin, std::uint32_t end) {
    for (int o = 0; o < kOut; ++o) {
      float* __restrict out = c.out[std::size_t(o)];
      const float* __restrict from_below = below[std::size_t(o)];
      for (std::uint32_t i = begin; i < end; ++i) out[i] += from_below[i];
    }
    when_final(begin, end);
  };
  if constexpr (kListing) {
    list.layers.resize(std::size_t(grid.dims()[2]));
    for (auto& layer : list.layers) layer.clear();
  }
  const Periodic& w = grid.periodic();
  // Whether j is of layer [begin, end) itself or of the next, which lies after it but round a periodic z.
  auto in_layer = [](std::uint32_t j, std::uint32_t begin, std::uint32_t end) {
    return kPeriodic ? j - begin < end - begin : j < end;
  };
  if constexpr (kFrom == PairList::Source::kList) {
    // The list holds the particles in the order the cells would visit them, each one's candidates in
    // the order of its forward ranges, those of its own layer first.
    list.schedule.for_each_layer_apart(
        grid,
        [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_begin, std::uint32_t next_end) {
          clear(z, begin, end, next_begin, next_end);
          const std::uint32_t* at = list.layers[std::size_t(z)].data();
          for (std::uint32_t i = begin; i < end; ++i) {
            ListedHome<Kernel, false, kPeriodic> home(kernel, c, w, listed2, i);
            std::uint32_t m = 1;
            for (; m <= at[0] && in_layer(at[m], begin, end); ++m) home.meet(at[m], c.out, nullptr);
            for (; m <= at[0]; ++m) home.meet(at[m], below, nullptr);
            home.add_to(i);
            at += 1 + at[0];
          }
        },
        last);
  } else {
    list.schedule.for_each_layer_apart(
        grid,
        [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_begin, std::uint32_t next_end) {
          clear(z, begin, end, next_begin, next_end);
          std::vector<std::uint32_t>* listing = kListing ? &list.layers[std::size_t(z)] : nullptr;
          grid.for_each_cell_of_layer(
              z, [&](std::uint32_t cell, std::uint32_t cell_begin, std::uint32_t cell_end) {
                for (std::uint32_t i = cell_begin; i < cell_end; ++i) {
                  std::size_t at = 0;
                  if constexpr (kListing) at = listing->size(), listing->push_back(0);
                  ListedHome<Kernel, kListing, kPeriodic> home(kernel, c, w, listed2, i);
                  grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
                    // a range lies wholly in one layer
                    const auto& to = in_layer(jb, begin, end) ? c.out : below;
                    for (std::uint32_t j = jb; j < je; ++j) home.meet(j, to, listing);
                  });
                  home.add_to(i);
                  if constexpr (kListing) (*listing)[at] = std::uint32_t(listing->size() - at - 1);
                }
              });
        },
        last);
  }
}

// listed_pass from the source the list chooses for this evaluation, and the list's record of it; returns
// that source.
template <class Kernel>
PairList::Source listed_pass(const ParticleSet& p, const UniformGrid& grid, PairList& list,
                             const Kernel& kernel, const PassColumns<Kernel::kInputs, Kernel::kOutputs>& c,
                             const Finish& when_final) {
  const PairList::Source source = list.source(p, grid);
  with_flags(
      [&]<bool kPeriodic>() {
        switch (source) {
          case PairList::Source::kList:
            listed_pass<PairList::Source::kList, kPeriodic>(grid, list, kernel, c, p.size(), when_final);
            break;
          case PairList::Source::kRangesListed:
            listed_pass<PairList::Source::kRangesListed, kPeriodic>(grid, list, kernel, c, p.size(),
                                                                    when_final);
            list.listed(p, grid);
            break;
          case PairList::Source::kRanges:
            listed_pass<PairList::Source::kRanges, kPeriodic>(grid, list, kernel, c, p.size(), when_final);
            break;
        }
      },
      grid.periodic().any());
  return source;
}

// The reference of a pass (for `forcelab check`): the same kernel on every pair i < j of the n particles
// within its range, in double precision, one pair at a time, no grid and no blocks; the offsets taken to
// their minimum images along w's periodic axes. Sets the sums.
template <class Kernel>
void reference_pass(const Kernel& kernel, const ReferenceColumns<Kernel::kInputs, Kernel::kOutputs>& c,
                    std::size_t n, const Periodic& w = {}) {
  constexpr int kIn = Kernel::kInputs, kOut = Kernel::kOutputs;
  for (int o = 0; o < kOut; ++o) std::fill(c.out[o], c.out[o] + n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      Pair<double, kIn> p;
      p.dx = w.image(c.x[j] - c.x[i], 0), p.dy = w.image(c.y[j] - c.y[i], 1),
      p.dz = w.image(c.z[j] - c.z[i], 2);
      p.r2 = p.dx * p.dx + p.dy * p.dy + p.dz * p.dz;
      if (!(p.r2 < double(kernel.cutoff2))) continue;
      if constexpr (kHasMinR2<Kernel>)
        if (p.r2 < double(kernel.min_r2)) continue;
      for (int q = 0; q < kIn; ++q) p.i[q] = c.in[q][i], p.j[q] = c.in[q][j];
      std::array<double, kOut> t;
      terms(kernel, p, t);
      double wi = 1.0, wj = 1.0;
      if constexpr (constexpr int q = weight_input<Kernel>(); q >= 0) wi = p.i[q], wj = p.j[q];
      for (int o = 0; o < kOut; ++o) c.out[o][i] += t[o] * wj, c.out[o][j] += Kernel::kShare[o] * t[o] * wi;
    }
}

// The columns of a pass that sums accelerations from the positions and, for a kernel with three inputs,
// the velocities (vx, vy, vz in that order): the pass of most models.
template <int kInputs>
PassColumns<kInputs, 3> acceleration_columns(ParticleSet& p) {
  static_assert(kInputs == 0 || kInputs == 3, "acceleration_columns: inputs are none or the velocity");
  std::array<const float*, kInputs> in{};
  if constexpr (kInputs == 3) in = {p.vx.data(), p.vy.data(), p.vz.data()};
  return {p.x.data(), p.y.data(), p.z.data(), in, {p.ax.data(), p.ay.data(), p.az.data()}};
}

// block_pass of such a kernel, with finish called after it.
template <class Kernel>
void acceleration_pass(const UniformGrid& grid, LayerSchedule& schedule, const Kernel& kernel, ParticleSet& p,
                       const Finish& finish) {
  block_pass(grid, schedule, kernel, acceleration_columns<Kernel::kInputs>(p), p.size(),
             PassPhases{.after_pass = &finish});
}

// reference_pass of such a kernel: the accelerations in double precision, in memory order, in the grid's
// periodic box (its cells are not used).
template <class Kernel>
std::vector<std::array<double, 3>> reference_accelerations(const Kernel& kernel, const ParticleSet& p,
                                                           const UniformGrid& grid) {
  static_assert(Kernel::kInputs == 0 || Kernel::kInputs == 3,
                "reference_accelerations: inputs are the velocity");
  ReferenceState s(p);
  std::array<const double*, Kernel::kInputs> in{};
  if constexpr (Kernel::kInputs == 3) in = {s.vx.data(), s.vy.data(), s.vz.data()};
  reference_pass(kernel, {s.x.data(), s.y.data(), s.z.data(), in, {s.ax.data(), s.ay.data(), s.az.data()}},
                 p.size(), grid.periodic());
  return s.accelerations();
}

// The sum of a kernel's pair energies (kHasEnergy) over every pair it interacts with, in double precision
// (the kernel called with V = double on the float positions widened; the inputs, if any, the velocities):
// a model's ForceModel::potential_energy. The pairs are those of the passes (r^2 in float against the
// cutoff), each met once by the earlier particle in memory order, whose partial sum takes it; the partial
// sums are added in memory order, so the total is the same for any thread count. The grid must be built on
// these positions, or within its skin of them.
template <class Kernel>
double pair_energy(const Kernel& kernel, const ParticleSet& p, const UniformGrid& grid) {
  constexpr int kIn = Kernel::kInputs;
  static_assert(kHasEnergy<Kernel, double>, "pair_energy: the kernel returns no energy");
  static_assert(weight_input<Kernel>() < 0, "pair_energy: a weighted kernel's energy is not a pair's");
  static_assert(kIn == 0 || kIn == 3, "pair_energy: inputs are the velocity");
  const std::array<const float*, 3> v = {p.vx.data(), p.vy.data(), p.vz.data()};
  std::vector<double> partial(p.size(), 0.0);
  const Periodic& w = grid.periodic();
  LayerSchedule schedule;
  schedule.for_each_cell_in_layers(grid, [&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
      double sum = 0.0;
      grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
        for (std::uint32_t j = jb; j < je; ++j) {
          const float dx = w.image(p.x[j] - xi, 0), dy = w.image(p.y[j] - yi, 1),
                      dz = w.image(p.z[j] - zi, 2);
          if (!interacts(kernel, MulAdd(dz, dz, MulAdd(dy, dy, dx * dx)))) continue;
          Pair<double, kIn> q;
          q.dx = w.image(double(p.x[j]) - xi, 0), q.dy = w.image(double(p.y[j]) - yi, 1),
          q.dz = w.image(double(p.z[j]) - zi, 2);
          q.r2 = q.dx * q.dx + q.dy * q.dy + q.dz * q.dz;
          for (int k = 0; k < kIn; ++k) q.i[k] = v[k][i], q.j[k] = v[k][j];
          std::array<double, Kernel::kOutputs> out;
          double u;
          kernel(q, out, u);
          sum += u;
        }
      });
      partial[i] = sum;
    }
  });
  double total = 0.0;
  for (double u : partial) total += u;
  return total;
}

}  // namespace engine
}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // FORCELAB_ENGINE_PAIR_LOOP_INL_H_
