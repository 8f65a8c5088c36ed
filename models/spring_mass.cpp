// spring_mass (models/spring_mass.h): its contact law as a pair kernel of the engine, and the model.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/core.h>

#include "engine/model.h"  // compiles this file once per SIMD target
#include "models/spring_mass.h"

FORCELAB_MODEL_BEGIN(spring_mass)

// The contact of i with j, per unit mass (so the sums are accelerations). Inputs: the velocity. Per pair in
// contact: one sqrt, one division, ~30 flops.
template <bool kShear, bool kAttraction>
struct ContactKernel {
  static constexpr int kInputs = 3, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  enum Input : int { kVx, kVy, kVz };  // the inputs, in the order the pass hands them
  float cutoff2, min_r2;               // d0^2; pairs closer than 1e-6 d0 have no normal and are skipped
  float d0, k, c, s, alpha;
  float half_k, half_alpha;  // k / 2 and alpha / 2 [N/m], for the energy
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out, V& energy) const {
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
    // U(d) = k (d0 - d)^2 / 2 + alpha (d^2 - d0^2) / 2 (spring_mass.h)
    energy = half_k * (d0 - d) * (d0 - d) + half_alpha * (p.r2 - d0 * d0);
  }
};

class SpringMass final : public ForceModel {
 public:
  static constexpr std::string_view
      kName = "spring_mass",
      kDescription = "single-pass spring-mass contact model (the seed's spring-force pass)";
  static std::vector<ParamSpec> parameters() {
    return {
        {"particle_mass", 0.00005, "kg", 0.0, kInf, true,
         "mass M of every particle (the SPH water's, Table 6.2)"},
        {"particle_radius", 0.00182675, "m", 0.0, kInf, true,
         "contact radius; particles touch at d0 = 2 * radius (default: half the seed water's spacing)"},
        {"stiffness", 50.0, "N/m", 0.0, kInf, false, "spring constant k of the contact"},
        {"damping", 0.01, "kg/s", 0.0, kInf, false, "dashpot c on the relative velocity"},
        {"shear", 0.005, "kg/s", 0.0, kInf, false,
         "friction s on the tangential relative velocity; 0 skips it"},
        {"attraction", 0.0, "N/m", 0.0, kInf, false,
         "cohesion alpha pulling touching particles together; 0 skips it"},
    };
  }
  static ModelTesting testing() {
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
    // -/+ (d* + A) / 2 with A = d0 / 100 = 0.02 mm, so the pair stays in contact however a scheme distorts
    // its orbit. w = sqrt(2 (k + alpha) / M).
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
    t.skips = {"spring_mass.shear=0", "grid.skin=0"};
    return t;
  }
  explicit SpringMass(const ParamValues& v)
      : mass_(float(param(v, "particle_mass"))),
        radius_(float(param(v, "particle_radius"))),
        stiffness_(float(param(v, "stiffness"))),
        damping_(float(param(v, "damping"))),
        shear_(float(param(v, "shear"))),
        attraction_(float(param(v, "attraction"))) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return 2.0f * radius_; }
  // The contact list's margin: the grid's cells then last as long as a list made at their build (both
  // until some particle has moved margin/2), where without a skin they go stale, and take the list with
  // them, as soon as one particle crosses a cell face, which on a lattice at rest is within a few steps.
  float default_skin() const override { return kListMargin; }
  bool supports(Kind) const override { return true; }  // boundary particles: contacts that do not move
  bool stable_dt_needs_acceleration() const override { return false; }
  void save_state(StateWriter& w, const UniformGrid& grid) const override { contacts_.save(w, grid); }
  void load_state(StateReader& r, const UniformGrid& grid) override { contacts_.load(r, grid); }

  // The contact pass on the engine's listed pairs (engine::listed_pass): from the contact list while it
  // holds, else from the grid's ranges, listing on the way. At cell = 1.1 d0 (the default skin) a cell holds
  // about 1.3 particles and its forward ranges about 18 candidates, few of them in contact (2.9 on the seed
  // scene at rest): walking the ranges costs more than the contacts, which the list saves. The profile times
  // the passes over the list (spring_mass.contact) apart from those over the ranges (spring_mass.ranges).
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override {
    const auto start = std::chrono::steady_clock::now();
    PairList::Source from{};
    with_kernel([&](const auto& kernel) {
      from = engine::listed_pass(p, grid, contacts_, kernel, engine::acceleration_columns<3>(p), finish);
    });
    profile.add(from == PairList::Source::kList ? "spring_mass.contact" : "spring_mass.ranges",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p,
                                                             const UniformGrid& grid) const override {
    std::vector<std::array<double, 3>> a;
    with_kernel([&](const auto& kernel) { a = engine::reference_accelerations(kernel, p, grid); });
    return a;
  }
  // The sum over pairs in contact of U(d) (spring_mass.h); the dashpots only dissipate.
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override {
    double u = 0.0;
    with_kernel([&](const auto& kernel) { u = engine::pair_energy(kernel, p, grid); });
    return u;
  }
  // Three limits, the smallest wins:
  //   springs   the largest eigenvalue of a particle's contact stiffness is at most 4k + 12 alpha in close
  //             packing (12 contacts; the central springs sum n n^T to 4 I, cohesion alpha (x_j - x_i) adds
  //             alpha I per contact), so omega_max^2 <= 2 (4k + 12 alpha) / M over the pair's relative
  //             motion, and explicit schemes need dt < 2 / omega_max;
  //   dashpots  c + s on at most the same 4 directions: dt < M / (4 (c + s));
  //   speed     no particle moves more than a fifth of a contact diameter per step, 0.2 d0 / |v|max, so
  //             contacts are met and resolved rather than passed through.
  double stable_dt(const StateBounds& b) const override {
    double dt = std::numeric_limits<double>::infinity();
    const double stiffness = 4.0 * double(stiffness_) + 12.0 * double(attraction_);
    if (stiffness > 0.0) dt = 2.0 / std::sqrt(2.0 * stiffness / mass_);
    if (damping_ + shear_ > 0.0f) dt = std::min(dt, double(mass_) / (4.0 * (damping_ + shear_)));
    if (b.max_speed > 0.0) dt = std::min(dt, 0.2 * 2.0 * double(radius_) / b.max_speed);
    return dt;
  }

 private:
  // How much farther than d0 the contact list reaches (a fraction of d0): the list holds until a particle
  // has moved half of it. Larger lists last longer and cost more per step.
  static constexpr float kListMargin = 0.1f;

  // f(kernel) with the contact kernel of this model's terms: shear and cohesion, where they are not 0,
  // are instantiations of the kernel rather than branches per pair.
  template <class F>
  void with_kernel(F&& f) const {
    const float inv_m = 1.0f / mass_, d0 = 2.0f * radius_;
    engine::with_flags(
        [&]<bool kShear, bool kAttraction>() {
          f(ContactKernel<kShear, kAttraction>{d0 * d0, (1e-6f * d0) * (1e-6f * d0), d0, stiffness_ * inv_m,
                                               damping_ * inv_m, shear_ * inv_m, attraction_ * inv_m,
                                               0.5f * stiffness_, 0.5f * attraction_});
        },
        shear_ > 0.0f, attraction_ > 0.0f);
  }

  float mass_, radius_, stiffness_, damping_, shear_, attraction_;
  // The contact list, reaching kListMargin d0 beyond d0.
  PairList contacts_{2.0f * radius_, kListMargin*(2.0f * radius_)};
};

FORCELAB_MODEL_END(spring_mass, SpringMass)
