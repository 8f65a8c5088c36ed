// spring_mass's contact law as a pair kernel of the engine, compiled once per SIMD target (Highway), and
// the model around it.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "models/spring_mass.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include "engine/pair_loop-inl.h"
#include "models/spring_mass.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
namespace {

// The contact of i with j, per unit mass (so the sums are accelerations). Inputs: the velocity. Per pair in
// contact: one sqrt, one division, ~30 flops.
template <bool kShear, bool kAttraction>
struct ContactKernel {
  static constexpr int kInputs = 3, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {-1, -1, -1};
  float cutoff2, min_r2;  // d0^2; pairs closer than 1e-6 d0 have no normal and are skipped
  float d0, k, c, s, alpha;
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V d = Sqrt(p.r2);
    const V inv_d = 1.0f / d;
    const V nx = p.dx * inv_d, ny = p.dy * inv_d, nz = p.dz * inv_d;
    const V rvx = p.j[0] - p.i[0], rvy = p.j[1] - p.i[1], rvz = p.j[2] - p.i[2];
    const V spring = -k * (d0 - d);
    out[0] = MulAdd(c, rvx, spring * nx), out[1] = MulAdd(c, rvy, spring * ny),
    out[2] = MulAdd(c, rvz, spring * nz);
    if constexpr (kShear) {
      const V vn = MulAdd(rvz, nz, MulAdd(rvy, ny, rvx * nx));
      // the tangential relative velocity v_rel - (v_rel . n) n, each component one fused multiply-add
      out[0] = MulAdd(s, MulAdd(-vn, nx, rvx), out[0]), out[1] = MulAdd(s, MulAdd(-vn, ny, rvy), out[1]);
      out[2] = MulAdd(s, MulAdd(-vn, nz, rvz), out[2]);
    }
    if constexpr (kAttraction)
      out[0] = MulAdd(alpha, p.dx, out[0]), out[1] = MulAdd(alpha, p.dy, out[1]),
      out[2] = MulAdd(alpha, p.dz, out[2]);
  }
};

}  // namespace

PairList::Source SpringMassPass(ParticleSet& p, const UniformGrid& grid, PairList& list,
                                const SpringMassConstants& m, const Finish& finish) {
  const PassColumns<3, 3> columns{p.x.data(),
                                  p.y.data(),
                                  p.z.data(),
                                  {p.vx.data(), p.vy.data(), p.vz.data()},
                                  {p.ax.data(), p.ay.data(), p.az.data()}};
  const float d02 = m.d0 * m.d0, min_r2 = (1e-6f * m.d0) * (1e-6f * m.d0);
  PairList::Source source{};
  engine::with_flags(
      [&]<bool kShear, bool kAttraction>() {
        const ContactKernel<kShear, kAttraction> kernel{d02, min_r2, m.d0, m.k, m.c, m.s, m.alpha};
        source = engine::listed_pass(p, grid, list, kernel, columns, finish);
      },
      m.s > 0.0f, m.alpha > 0.0f);
  return source;
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace forcelab {

HWY_EXPORT(SpringMassPass);

std::vector<ParamSpec> SpringMass::parameters() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {
      {"particle_mass", 0.00005, "kg", 0.0, inf, true,
       "mass M of every particle (the SPH water's, Table 6.2)"},
      {"particle_radius", 0.00182675, "m", 0.0, inf, true,
       "contact radius; particles touch at d0 = 2 * radius (default: half the seed water's spacing)"},
      {"stiffness", 50.0, "N/m", 0.0, inf, false, "spring constant k of the contact"},
      {"damping", 0.01, "kg/s", 0.0, inf, false, "dashpot c on the relative velocity"},
      {"shear", 0.005, "kg/s", 0.0, inf, false, "friction s on the tangential relative velocity; 0 skips it"},
      {"attraction", 0.0, "N/m", 0.0, inf, false,
       "cohesion alpha pulling touching particles together; 0 skips it"},
  };
}

SpringMass::SpringMass(const ParamValues& v)
    : mass_(float(param(v, "particle_mass"))),
      radius_(float(param(v, "particle_radius"))),
      stiffness_(float(param(v, "stiffness"))),
      damping_(float(param(v, "damping"))),
      shear_(float(param(v, "shear"))),
      attraction_(float(param(v, "attraction"))) {}

// The contact pass on the engine's listed pairs (engine::listed_pass): from the contact list while it holds,
// else from the grid's ranges, listing on the way. At cell = 1.1 d0 (the default skin) a cell holds about
// 1.3 particles and its forward ranges about 18 candidates, few of them in contact (2.9 on the seed scene at
// rest): walking the ranges costs more than the contacts, which the list saves. The profile times the
// passes over the list (spring_mass.contact) apart from those over the ranges (spring_mass.ranges).
void SpringMass::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) {
  const auto start = std::chrono::steady_clock::now();
  const float inv_m = 1.0f / mass_;
  const SpringMassConstants m{2.0f * radius_, stiffness_ * inv_m, damping_ * inv_m, shear_ * inv_m,
                              attraction_ * inv_m};
  const PairList::Source from = HWY_DYNAMIC_DISPATCH(SpringMassPass)(p, grid, contacts_, m, finish);
  profile.add(from == PairList::Source::kList ? "spring_mass.contact" : "spring_mass.ranges",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

std::optional<double> SpringMass::potential_energy(const ParticleSet& p, const UniformGrid& grid) const {
  const double d0 = 2.0 * double(radius_), d02 = d0 * d0, k = stiffness_, alpha = attraction_;
  const float d02f = float(d02);
  // Each pair's energy goes to the earlier particle; the per-particle sums are then added in memory order,
  // so the total is the same for any thread count.
  std::vector<double> e(p.size(), 0.0);
  LayerSchedule schedule;
  schedule.for_each_cell_in_layers(grid, [&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
      double sum = 0.0;
      grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
        for (std::uint32_t j = jb; j < je; ++j) {
          const float dx = p.x[j] - xi, dy = p.y[j] - yi, dz = p.z[j] - zi;
          const float r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= d02f) continue;
          const double d = std::sqrt(double(r2));
          sum += 0.5 * k * (d0 - d) * (d0 - d) + 0.5 * alpha * (double(r2) - d02);
        }
      });
      e[i] = sum;
    }
  });
  double total = 0.0;
  for (double v : e) total += v;
  return total;
}

// Three limits, the smallest wins:
//   springs   the largest eigenvalue of a particle's contact stiffness is at most 4k + 12 alpha in close
//             packing (12 contacts; the central springs sum n n^T to 4 I, cohesion alpha (x_j - x_i) adds
//             alpha I per contact), so omega_max^2 <= 2 (4k + 12 alpha) / M over the pair's relative motion,
//             and explicit schemes need dt < 2 / omega_max;
//   dashpots  c + s on at most the same 4 directions: dt < M / (4 (c + s));
//   speed     no particle moves more than a fifth of a contact diameter per step, 0.2 d0 / |v|max, so
//             contacts are met and resolved rather than passed through.
double SpringMass::stable_dt(const StateBounds& b) const {
  double dt = std::numeric_limits<double>::infinity();
  const double stiffness = 4.0 * double(stiffness_) + 12.0 * double(attraction_);
  if (stiffness > 0.0) dt = 2.0 / std::sqrt(2.0 * stiffness / mass_);
  if (damping_ + shear_ > 0.0f) dt = std::min(dt, double(mass_) / (4.0 * (damping_ + shear_)));
  if (b.max_speed > 0.0) dt = std::min(dt, 0.2 * 2.0 * double(radius_) / b.max_speed);
  return dt;
}

}  // namespace forcelab
#endif  // HWY_ONCE
