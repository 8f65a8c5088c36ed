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
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  enum Input : int { kVx, kVy, kVz };  // the inputs, in the order the pass hands them
  float cutoff2, min_r2;               // d0^2; pairs closer than 1e-6 d0 have no normal and are skipped
  float d0, k, c, s, alpha;
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V d = Sqrt(p.r2);
    const V inv_d = 1.0f / d;
    const V nx = p.dx * inv_d, ny = p.dy * inv_d, nz = p.dz * inv_d;
    const V rvx = p.j[kVx] - p.i[kVx], rvy = p.j[kVy] - p.i[kVy], rvz = p.j[kVz] - p.i[kVz];  // v_j - v_i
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

void SpringMassReference(const ReferenceColumns<3, 3>& columns, std::size_t n, const SpringMassConstants& m) {
  const float d02 = m.d0 * m.d0, min_r2 = (1e-6f * m.d0) * (1e-6f * m.d0);
  engine::with_flags(
      [&]<bool kShear, bool kAttraction>() {
        engine::reference_pass(ContactKernel<kShear, kAttraction>{d02, min_r2, m.d0, m.k, m.c, m.s, m.alpha},
                               columns, n);
      },
      m.s > 0.0f, m.alpha > 0.0f);
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/core.h>

#include "engine/pair_sum.h"

namespace forcelab {

HWY_EXPORT(SpringMassPass);
HWY_EXPORT(SpringMassReference);

ModelTesting SpringMass::testing() {
  ModelTesting t;
  // 512 touching particles at rest, 0.95 d0 apart (every bond of the lattice a contact), in a closed box.
  t.scene = R"(
[simulation]
dt = 0.0001
steps = 100
[domain]
min = [0, 0, 0]
max = [0.05, 0.05, 0.05]
gravity = [0, 0, -9.81]
[[block]]
min = [0.01, 0.01, 0.0]
count = [8, 8, 8]
spacing = 0.0034708
)";
  t.stiffness = "stiffness";
  t.stability_stiffnesses = {25.0, 50.0, 100.0};
  t.lengths = {"particle_radius"};
  // The oscillator (validation/stability.h): d* = d0 / 2 = 1 mm with cohesion = k; the particles at
  // -/+ (d* + A) / 2 with A = d0 / 100 = 0.02 mm, so the pair stays in contact however a scheme distorts its
  // orbit. w = sqrt(2 (k + alpha) / M).
  t.stability_scene = "oscillator";
  t.stability_overrides = [](double k) {
    return std::vector<std::string>{fmt::format("spring_mass.attraction={:.9g}", k),
                                    "block.0.min=[-0.00101,-0.0005,-0.0005]",
                                    "block.1.min=[0.00001,-0.0005,-0.0005]"};
  };
  auto omega = [](const ParamValues& v) {
    return std::sqrt(2.0 * (param(v, "stiffness") + param(v, "attraction")) / param(v, "particle_mass"));
  };
  t.stability_duration = [omega](const ParamValues& v, const std::string&) {
    return 20.0 * 2.0 * std::numbers::pi / omega(v);
  };
  t.theory = [omega](const ParamValues& v, const std::string& integrator,
                     double duration) -> StabilityTheory {
    const double w = omega(v);
    if (integrator == "rk4") return {2.0 * std::numbers::sqrt2 / w, "2.83/w"};
    if (integrator == "explicit_euler")  // energy grows by exp(w^2 dt t): the bound is passed over 3/4 of t
      return {std::log(kGrowthBound) / (w * w * 0.75 * duration),
              "none: energy grows as exp(w^2 dt t); the growth bound is passed at ln 1.5 / (0.75 w^2 t)"};
    return {2.0 / w, "2/w"};
  };
  t.sweep = [](bool full) {
    const std::vector<std::string> all = {"explicit_euler", "symplectic_euler", "leapfrog", "rk4"};
    const auto fluid = full ? std::vector<std::string>{"symplectic_euler", "leapfrog", "rk4"}
                            : std::vector<std::string>{"leapfrog"};
    const auto spacings = full ? std::vector<double>{1.0, 0.5, 0.35} : std::vector<double>{1.0, 0.5};
    // The pair cases cost milliseconds: every integrator over two decades of dt.
    auto runs =
        sweep_runs("spring_pair", "spring_mass", all, {100, 30, 10, 3, 1}, {1.0}, {{"damping", {0.0, 0.02}}});
    for (auto& r : sweep_runs("oscillator", "spring_mass", all, {8, 4, 2, 1, 0.5, 0.25}, {1.0}, {}))
      runs.push_back(std::move(r));
    // The default sweep runs the finer spacing at the scene's dt, and at dt = "auto" with the softer springs
    // only (there the stiffest took 73 s on one core, of the 990 s all runs took), so that `make compare`
    // takes ten minutes.
    for (auto& r : sweep_runs("dam_break", "spring_mass", fluid, {1, 0.5, 0.25},
                              full ? spacings : std::vector{1.0}, {{"stiffness", {50.0, 200.0, 800.0}}}))
      runs.push_back(std::move(r));
    if (!full)
      for (auto& r :
           sweep_runs("dam_break", "spring_mass", fluid, {1}, {0.5}, {{"stiffness", {50.0, 200.0, 800.0}}}))
        runs.push_back(std::move(r));
    // dt = "auto" at each stiffness, to four times the stiffest fixed-dt one.
    for (auto& r : sweep_runs("dam_break", "spring_mass", {"leapfrog"}, {1}, {1.0},
                              {{"stiffness", {50.0, 200.0, 800.0, 3200.0}}}, true))
      runs.push_back(std::move(r));
    for (auto& r : sweep_runs(
             "dam_break", "spring_mass", {"leapfrog"}, {1}, full ? std::vector{0.5, 0.35} : std::vector{0.5},
             {{"stiffness", full ? std::vector{50.0, 200.0, 800.0, 3200.0} : std::vector{50.0, 200.0}}},
             true))
      runs.push_back(std::move(r));
    // The other dam breaks, at their own setting and at dt = "auto" over the stiffnesses.
    // The small column's particles weigh an eighth: its stiffnesses are an eighth too, the same k / M.
    for (const auto& [c, scale] : {std::pair{"dam_break_small", 0.125}, std::pair{"dam_break_ko", 1.0}}) {
      for (auto& r : sweep_runs(c, "spring_mass", {"leapfrog"}, {1}, {1.0}, {})) runs.push_back(std::move(r));
      for (auto& r :
           sweep_runs(c, "spring_mass", {"leapfrog"}, {1}, {1.0},
                      {{"stiffness", {50.0 * scale, 200.0 * scale, 800.0 * scale, 3200.0 * scale}}}, true))
        runs.push_back(std::move(r));
    }
    return runs;
  };
  t.skips = {"spring_mass.shear=0", "grid.skin=0"};
  return t;
}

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
SpringMassConstants SpringMass::constants() const {
  const float inv_m = 1.0f / mass_;
  return {2.0f * radius_, stiffness_ * inv_m, damping_ * inv_m, shear_ * inv_m, attraction_ * inv_m};
}

void SpringMass::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) {
  const auto start = std::chrono::steady_clock::now();
  const SpringMassConstants m = constants();
  const PairList::Source from = HWY_DYNAMIC_DISPATCH(SpringMassPass)(p, grid, contacts_, m, finish);
  profile.add(from == PairList::Source::kList ? "spring_mass.contact" : "spring_mass.ranges",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

std::vector<std::array<double, 3>> SpringMass::reference_accelerations(const ParticleSet& p) const {
  ReferenceState s(p);
  HWY_DYNAMIC_DISPATCH(SpringMassReference)
  ({s.x.data(),
    s.y.data(),
    s.z.data(),
    {s.vx.data(), s.vy.data(), s.vz.data()},
    {s.ax.data(), s.ay.data(), s.az.data()}},
   p.size(), constants());
  return s.accelerations();
}

std::optional<double> SpringMass::potential_energy(const ParticleSet& p, const UniformGrid& grid) const {
  const double d0 = 2.0 * double(radius_), d02 = d0 * d0, k = stiffness_, alpha = attraction_;
  return sum_over_pairs(p, grid, float(d02), [&](double r2) {
    const double d = std::sqrt(r2);
    return 0.5 * k * (d0 - d) * (d0 - d) + 0.5 * alpha * (r2 - d02);
  });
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
