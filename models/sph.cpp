#include "models/sph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#ifdef __AVX__
#include <immintrin.h>
#endif

#include "core/columns.h"
#include "models/sph_kernels.h"

namespace forcelab {

std::vector<ParamSpec> Sph::parameters() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {
      {"particle_mass", 0.00005, "kg", 0.0, inf, true, "mass M of every particle (Table 6.2)"},
      {"rest_density", 1000.0, "kg/m^3", 0.0, inf, true, "rest density rho_rest (Table 6.2)"},
      {"rest_pressure", 0.0, "Pa", -inf, inf, false, "pressure p_rest at rest density (Table 6.2)"},
      {"gas_stiffness", 1.5, "m^2/s^2", 0.0, inf, false,
       "k_gas in p = p_rest + k_gas (rho - rho_rest); sound speed sqrt(k_gas) (Table 6.2)"},
      {"kernel_length", 0.00641, "m", 0.0, inf, true, "smoothing kernel support h (Table 6.2)"},
      {"viscosity", 0.1, "Pa s", 0.0, inf, false,
       "dynamic viscosity mu (not in Table 6.2; see README for the choice); 0 skips the viscosity term"},
  };
}

Sph::Sph(const ParamValues& v)
    : mass_(float(param(v, "particle_mass"))),
      rest_density_(float(param(v, "rest_density"))),
      rest_pressure_(float(param(v, "rest_pressure"))),
      gas_stiffness_(float(param(v, "gas_stiffness"))),
      h_(float(param(v, "kernel_length"))),
      viscosity_(float(param(v, "viscosity"))) {}

void Sph::attach(ParticleSet& p) {
  density_ = p.add_column("density", true);
  pressure_ = p.add_column("pressure", true);
}

void Sph::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) {
  {
    ScopedTimer t(profile, "sph.density");
    density_pass(p, grid);
  }
  ScopedTimer t(profile, "sph.force");
  // The option picks an instantiation once per evaluation; the pair loop carries no branch on it.
  if (viscosity_ > 0.0f)
    force_pass<true>(p, grid);
  else
    force_pass<false>(p, grid);
  // After the pass, not on each layer as the pass finishes it: a block loads up to 15 lanes past its range,
  // which may be particles of a layer another thread has finished, and finish may change their velocities.
  finish_in_chunks(p.size(), finish);
}

namespace {

constexpr std::uint32_t L = UniformGrid::kLanes;

// Each pass meets every pair once, from the earlier of its two cells (UniformGrid::for_each_forward_range),
// and adds the pair's term to both particles: half the pairs of a gather over all neighbours. The home
// particles are a group a .. a + K - 1 of one cell (K <= kHomes; they share each block's loads). A block
// is 16 candidates j0 .. j0 + 15 of a range, lanes [0, lanes) in it; a's own row starts at a + 1, which
// holds the other homes too, so home a + k's lanes start past a + k. The home sums stay in acc, lane by
// lane; the candidates' shares go straight to their columns with a masked store, as lanes past the range
// may belong to particles another thread writes. Free functions with restrict pointers and by-value
// arguments, so that nothing the loops read aliases what they write and GCC vectorises them.

// The forward ranges of one home cell from a + 1.
struct Ranges {
  std::uint32_t begin[5], end[5];
  int count = 0;
};

inline Ranges forward_ranges(const UniformGrid& grid, std::uint32_t c, std::uint32_t from) {
  Ranges r;
  grid.for_each_forward_range(c, from, [&](std::uint32_t b, std::uint32_t e) {
    r.begin[r.count] = b, r.end[r.count] = e, ++r.count;
  });
  return r;
}

// The first lane of a block at j0 that is a candidate of b.
inline std::uint32_t first_lane(std::uint32_t j0, std::uint32_t b) {
  return j0 <= b ? b + 1 - j0 : 0u;
}

// lo[k] = the first lane of a block at j0 that is a candidate of home a + k: in the homes' own row
// (kOwnRow) first_lane's, in every other range 0.
template <int K, bool kOwnRow>
inline void first_lanes(std::uint32_t j0, std::uint32_t a, std::uint32_t* lo) {
  for (int k = 0; k < K; ++k) lo[k] = kOwnRow ? first_lane(j0, a + std::uint32_t(k)) : 0u;
}

// The sum of lanes [0, L) of acc, as a fixed tree of halves: with AVX, a few adds and shuffles on registers
// instead of a chain of 15 scalar adds through memory; the portable loop adds in the same order, so both
// give the same bits.
inline float lane_sum(const float* acc) {
#ifdef __AVX__
  static_assert(L == 16);
  const __m256 a = _mm256_add_ps(_mm256_loadu_ps(acc), _mm256_loadu_ps(acc + 8));       // l + (l + 8)
  const __m128 b = _mm_add_ps(_mm256_castps256_ps128(a), _mm256_extractf128_ps(a, 1));  // l + (l + 4)
  const __m128 c = _mm_add_ps(b, _mm_movehl_ps(b, b));                                  // l + (l + 2)
  return _mm_cvtss_f32(_mm_add_ss(c, _mm_shuffle_ps(c, c, 1)));                         // 0 + 1
#else
  float v[L];
  for (std::uint32_t l = 0; l < L; ++l) v[l] = acc[l];
  for (std::uint32_t w = L / 2; w > 0; w /= 2)
    for (std::uint32_t l = 0; l < w; ++l) v[l] += v[l + w];
  return v[0];
#endif
}

// The mask of lane l of a block at j0 for home a + k: the lane's range mask `in`, and 0 for a candidate at
// or before the home itself. Only the homes' own row (kOwnRow), which starts at a + 1, holds such
// candidates, and for k = 0 not even it: every other range lies wholly after the homes.
template <int k, bool kOwnRow>
inline float home_mask(float in, std::uint32_t l, const std::uint32_t* lo) {
  if constexpr (k == 0 || !kOwnRow)
    return in;
  else
    return l >= lo[k] ? in : 0.0f;
}

// Pass 1: the poly6 factors (h^2 - r^2)^3 of homes a .. a + K - 1 (positions hx, hy, hz) with the
// candidates [begin, end), 0 beyond h: the candidates' shares added to S, the homes' to acc lane by lane.
// Inlined into density_home, so that acc stays in registers from one range to the next.
template <int K, bool kOwnRow>
[[gnu::always_inline]] inline void density_blocks(const float* __restrict X, const float* __restrict Y,
                                                  const float* __restrict Z, float* __restrict S,
                                                  std::uint32_t begin, std::uint32_t end, std::uint32_t a,
                                                  const float* __restrict hx, const float* __restrict hy,
                                                  const float* __restrict hz, float h2,
                                                  float* __restrict acc) {
  for (std::uint32_t j0 = begin; j0 < end; j0 += L) {
    const std::uint32_t lanes = end - j0;
    std::uint32_t lo[K];
    first_lanes<K, kOwnRow>(j0, a, lo);
#pragma omp simd
    for (std::uint32_t l = 0; l < L; ++l) {
      const std::size_t j = std::size_t(j0) + l;
      const float in = l < lanes ? 1.0f : 0.0f;  // lanes past the range hold finite values
      float w = 0.0f;
      [&]<int... k>(std::integer_sequence<int, k...>) {
        (
            (void)[&] {
              const float dx = X[j] - hx[k], dy = Y[j] - hy[k], dz = Z[j] - hz[k];
              const float wk =
                  home_mask<k, kOwnRow>(in, l, lo) * kernels::poly6_factor(h2, dx * dx + dy * dy + dz * dz);
              acc[k * L + l] += wk;
              w += wk;
            }(),
            ...);
      }
      (std::make_integer_sequence<int, K>{});
      if (l < lanes) S[j] += w;
    }
  }
}

// Pass 1 for the homes a .. a + K - 1 and their forward ranges r: their sums returned in sum[0 .. K).
template <int K>
void density_home(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                  float* __restrict S, const Ranges r, std::uint32_t a, float h2, float* __restrict sum) {
  float hx[K], hy[K], hz[K];
  for (int k = 0; k < K; ++k) hx[k] = X[a + k], hy[k] = Y[a + k], hz[k] = Z[a + k];
  float acc[K * L] = {};
  density_blocks<K, true>(X, Y, Z, S, r.begin[0], r.end[0], a, hx, hy, hz, h2, acc);
  for (int q = 1; q < r.count; ++q)
    density_blocks<K, false>(X, Y, Z, S, r.begin[q], r.end[q], a, hx, hy, hz, h2, acc);
  for (int k = 0; k < K; ++k) sum[k] = lane_sum(acc + k * L);
}

// What pass 2 needs of a home particle: position, c p/rho^2, velocity, c mu/rho (0 without viscosity),
// c = M 45/(pi h^6).
struct Home {
  float x, y, z, pt, vx, vy, vz, mi;
};

// Pass 2: the pressure and viscosity terms of homes a .. a + K - 1 (hm, in h) with the candidates [begin,
// end), equal and opposite on the two particles of a pair: the candidates' shares added to AX, AY, AZ, the
// homes' to acc lane by lane (acc[(3 k + axis) L + lane]). Inlined into force_home, as density_blocks.
template <int K, bool kViscous, bool kOwnRow>
[[gnu::always_inline]] inline void force_blocks(const float* __restrict X, const float* __restrict Y,
                                                const float* __restrict Z, const float* __restrict P,
                                                const float* __restrict R, const float* __restrict VX,
                                                const float* __restrict VY, const float* __restrict VZ,
                                                float* __restrict AX, float* __restrict AY,
                                                float* __restrict AZ, std::uint32_t begin, std::uint32_t end,
                                                std::uint32_t a, const Home* __restrict hm, float h,
                                                float min_r2, float* __restrict acc) {
  for (std::uint32_t j0 = begin; j0 < end; j0 += L) {
    const std::uint32_t lanes = end - j0;
    std::uint32_t lo[K];
    first_lanes<K, kOwnRow>(j0, a, lo);
#pragma omp simd
    for (std::uint32_t l = 0; l < L; ++l) {
      const std::size_t j = std::size_t(j0) + l;
      const float in = l < lanes ? 1.0f : 0.0f;  // lanes past the range hold finite values: in * f = 0
      float gx = 0.0f, gy = 0.0f, gz = 0.0f;     // the candidate's share: minus the home particles'
      [&]<int... k>(std::integer_sequence<int, k...>) {
        (
            (void)[&] {
              const Home& i = hm[k];
              const float mask = home_mask<k, kOwnRow>(in, l, lo);
              float* __restrict out = acc + 3 * k * L;
              const float dx = X[j] - i.x, dy = Y[j] - i.y, dz = Z[j] - i.z;  // x_j - x_i
              const float r2 = dx * dx + dy * dy + dz * dz;
              const float rr = std::sqrt(std::max(r2, min_r2));
              // (h - r) with the lane's mask, one multiplication for both terms: fall^2 is the spiky
              // gradient's factor (kernels::spiky_gradient_factor) and fall the viscosity kernel's
              const float fall = mask * kernels::viscosity_laplacian_factor(h, rr);
              const float s = (i.pt + P[j]) * (fall * fall) / rr;
              float fx = -s * dx, fy = -s * dy, fz = -s * dz;  // along x_i - x_j
              if constexpr (kViscous) {
                const float w = i.mi * fall * R[j];  // mu (h - r)/(rho_i rho_j)
                fx += w * (VX[j] - i.vx), fy += w * (VY[j] - i.vy), fz += w * (VZ[j] - i.vz);
              }
              out[l] += fx, out[L + l] += fy, out[2 * L + l] += fz;
              gx -= fx, gy -= fy, gz -= fz;
            }(),
            ...);
      }
      (std::make_integer_sequence<int, K>{});
      if (l < lanes) AX[j] += gx, AY[j] += gy, AZ[j] += gz;
    }
  }
}

// Pass 2 for the homes a .. a + K - 1 (hs) and their forward ranges r: their sums returned in
// sum[3 k + axis].
template <int K, bool kViscous>
void force_home(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                const float* __restrict P, const float* __restrict R, const float* __restrict VX,
                const float* __restrict VY, const float* __restrict VZ, float* __restrict AX,
                float* __restrict AY, float* __restrict AZ, const Ranges r, const Home* __restrict hs,
                std::uint32_t a, float h, float min_r2, float* __restrict sum) {
  Home hm[K];
  for (int k = 0; k < K; ++k) hm[k] = hs[k];
  float acc[3 * K * L] = {};
  force_blocks<K, kViscous, true>(X, Y, Z, P, R, VX, VY, VZ, AX, AY, AZ, r.begin[0], r.end[0], a, hm, h,
                                  min_r2, acc);
  for (int q = 1; q < r.count; ++q)
    force_blocks<K, kViscous, false>(X, Y, Z, P, R, VX, VY, VZ, AX, AY, AZ, r.begin[q], r.end[q], a, hm, h,
                                     min_r2, acc);
  for (int k = 0; k < 3 * K; ++k) sum[k] = lane_sum(acc + k * L);
}

// The most particles of a cell that share a block's loads: both passes take a cell's particles up to this
// many at a time (measured: 4 runs the passes 1.14 to 1.25x faster than 2; 8 no faster than 4 in pass 1).
constexpr int kHomes = 4;

// visit(std::integral_constant<int, k>{}, a, r) for the runtime k in [1, N].
template <int N, class Visit>
inline void visit_group(std::uint32_t k, Visit& visit, std::uint32_t a, const Ranges& r) {
  if constexpr (N > 1)
    if (k < std::uint32_t(N)) return visit_group<N - 1>(k, visit, a, r);
  visit(std::integral_constant<int, N>{}, a, r);
}

// Calls visit(std::integral_constant<int, K>{}, a, ranges) for every cell's particles up to N at a time
// (homes a .. a + K - 1, K <= N; a cell's last group may be smaller), with their forward ranges: the
// homes of a group share each block's loads of the candidates.
// first and last as UniformGrid::for_each_cell_in_layers's.
template <int N, class Visit, class First, class Last = UniformGrid::NoRange>
void for_each_home_group(const UniformGrid& grid, Visit&& visit, First&& first, Last&& last = {}) {
  grid.for_each_cell_in_layers(
      [&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
        for (std::uint32_t a = begin; a < end; a += N)
          visit_group<N>(std::min<std::uint32_t>(end - a, N), visit, a, forward_ranges(grid, c, a + 1));
      },
      first, last);
}

}  // namespace

// Pass 1. Per candidate and particle: 9 flops on x, y, z, no branch (outside the kernel the factor is 0):
// each block of 16 candidates is one vector iteration. Writes rho_i, p_i, and for pass 2 p_i/rho_i^2 times
// the pressure kernel's coefficient, and 1/rho_i.
void Sph::density_pass(ParticleSet& p, const UniformGrid& grid) {
  const float h2 = h_ * h_;
  const float scale = float(mass_ * kernels::poly6_coefficient(h_));
  const std::size_t n = p.size();
  pressure_term_.resize(n + ParticleSet::kSlack);
  inv_density_.resize(n + ParticleSet::kSlack);
  float* rho = p.column(density_).data();  // the sums of pass 1 until they are finished
  float* pr = p.column(pressure_).data();
  float *pt = pressure_term_.data(), *inv_rho = inv_density_.data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float pressure_scale = float(mass_ * kernels::spiky_gradient_coefficient(h_));
  const float rest_pressure = rest_pressure_, gas_stiffness = gas_stiffness_, rest_density = rest_density_;
  auto clear = [&](std::uint32_t begin, std::uint32_t end) { zero_range(begin, end, rho); };
  // A plain loop: with omp simd the compiler's vector code gave other bits than the loop of before.
  auto finish = [&](std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float d = std::max(1.0f, scale * (rho[i] + h2 * h2 * h2));  // + the particle's own term
      const float pi = rest_pressure + gas_stiffness * (d - rest_density);
      rho[i] = d;
      pr[i] = pi;
      pt[i] = pressure_scale * pi / (d * d);
      inv_rho[i] = 1.0f / d;
    }
  };
  for_each_home_group<kHomes>(
      grid,
      [&](auto k, std::uint32_t a, const Ranges& r) {
        constexpr int K = decltype(k)::value;
        float sum[K];
        density_home<K>(px, py, pz, rho, r, a, h2, sum);
        for (int i = 0; i < K; ++i) rho[a + std::uint32_t(i)] += sum[i];
      },
      clear, finish);
}

// Pass 2. Per candidate and particle: one sqrt, one division, ~30 flops, no branch: r is floored at 1e-6 h
// and the kernel factors are 0 outside the kernel, so each block of 16 candidates is one vector iteration.
template <bool kViscous>
void Sph::force_pass(ParticleSet& p, const UniformGrid& grid) const {
  const float h = h_, min_r2 = (1e-6f * h) * (1e-6f * h);
  const float mu = float(mass_ * kernels::viscosity_laplacian_coefficient(h_)) * viscosity_;
  const float* pt = pressure_term_.data();
  const float* inv_rho = inv_density_.data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  float *ax = p.ax.data(), *ay = p.ay.data(), *az = p.az.data();
  auto clear = [&](std::uint32_t begin, std::uint32_t end) { zero_range(begin, end, ax, ay, az); };
  auto home = [&](std::uint32_t i) {
    return Home{px[i], py[i], pz[i], pt[i], vx[i], vy[i], vz[i], kViscous ? mu * inv_rho[i] : 0.0f};
  };
  for_each_home_group<kHomes>(
      grid,
      [&](auto k, std::uint32_t a, const Ranges& r) {
        constexpr int K = decltype(k)::value;
        Home hs[K];
        for (int i = 0; i < K; ++i) hs[i] = home(a + std::uint32_t(i));
        float sum[3 * K];
        force_home<K, kViscous>(px, py, pz, pt, inv_rho, vx, vy, vz, ax, ay, az, r, hs, a, h, min_r2, sum);
        for (int i = 0; i < K; ++i) {
          const std::uint32_t q = a + std::uint32_t(i);
          ax[q] += sum[3 * i], ay[q] += sum[3 * i + 1], az[q] += sum[3 * i + 2];
        }
      },
      clear);
}

// Three explicit limits (Monaghan 1992; Mueller et al. 2003), the smallest wins:
//   CFL       0.4 h / (c + |v|max),  c = sqrt(dp/drho) = sqrt(k_gas)
//   force     0.25 sqrt(h / |a|max)
//   viscous   0.125 h^2 rho_rest / mu
double Sph::stable_dt(const StateBounds& b) const {
  const double h = h_;
  double dt = 0.4 * h / (std::sqrt(double(gas_stiffness_)) + b.max_speed);
  if (b.max_acceleration > 0.0) dt = std::min(dt, 0.25 * std::sqrt(h / b.max_acceleration));
  if (viscosity_ > 0.0f) dt = std::min(dt, 0.125 * h * h * rest_density_ / viscosity_);
  return dt;
}

}  // namespace forcelab
