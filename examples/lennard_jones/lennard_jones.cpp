// lennard_jones: the Lennard-Jones 12-6 pair potential, truncated and shifted at the cutoff r_c, as a
// forcelab plug-in built outside forcelab's tree (README "Writing a model"). For r < r_c:
//   U(r) = 4 eps [(sigma/r)^12 - (sigma/r)^6] - U_12-6(r_c),   a_i = (1/M) sum_j 24 eps / r^2
//          [2 (sigma/r)^12 - (sigma/r)^6] (x_i - x_j)
// The kernel is compiled once per SIMD target (Highway's foreach_target) and run by forcelab's engine.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "lennard_jones.cpp"  // this file, found on the include path
#include <hwy/foreach_target.h>                 // IWYU pragma: keep

#include "engine/pair_loop-inl.h"

#ifndef LENNARD_JONES_CONSTANTS  // once, not per target: the exported passes take them
#define LENNARD_JONES_CONSTANTS
namespace lennard_jones {
struct Constants {
  float cutoff2, min_r2;  // r_c^2; pairs closer than 0.01 sigma are skipped (no force is finite there)
  float sigma2, scale;    // sigma^2, 24 eps / M
};
}  // namespace lennard_jones
#endif

HWY_BEFORE_NAMESPACE();
namespace lennard_jones::HWY_NAMESPACE {
using namespace forcelab::HWY_NAMESPACE;  // the engine and the vector operations of this target
using forcelab::Pair, forcelab::PassColumns, forcelab::ReferenceColumns, forcelab::Share;

struct Kernel : Constants {
  static constexpr int kInputs = 0, kOutputs = 3;  // reads positions only, sums an acceleration
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V s2 = sigma2 / p.r2, s6 = s2 * s2 * s2;
    const V f = scale * s6 * MulAdd(2.0f, s6, -1.0f) / p.r2;  // > 0: repulsive, along x_i - x_j
    out[0] = -f * p.dx, out[1] = -f * p.dy, out[2] = -f * p.dz;
  }
};

void Pass(forcelab::ParticleSet& p, const forcelab::UniformGrid& grid, forcelab::LayerSchedule& schedule,
          const Constants& c, const forcelab::Finish& finish) {
  engine::block_pass(
      grid, schedule, Kernel{c},
      PassColumns<0, 3>{p.x.data(), p.y.data(), p.z.data(), {}, {p.ax.data(), p.ay.data(), p.az.data()}},
      p.size(), forcelab::LayerSchedule::NoRange{}, &finish);
}
void Reference(forcelab::ReferenceState& s, const Constants& c) {  // the same kernel in double, for check
  engine::reference_pass(
      Kernel{c},
      ReferenceColumns<0, 3>{s.x.data(), s.y.data(), s.z.data(), {}, {s.ax.data(), s.ay.data(), s.az.data()}},
      s.x.size());
}
}  // namespace lennard_jones::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include "core/plugin.h"
#include "engine/pair_sum.h"

namespace lennard_jones {
HWY_EXPORT(Pass);
HWY_EXPORT(Reference);

using namespace forcelab;

class LennardJones final : public ForceModel {
 public:
  static constexpr std::string_view kName = "lennard_jones";
  static std::vector<ParamSpec> parameters() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return {
        {"particle_mass", 0.00005, "kg", 0.0, inf, true, "mass M of every particle"},
        {"sigma", 0.0032548, "m", 0.0, inf, true, "length sigma (lattice spacing 2^(1/6) sigma = 3.65 mm)"},
        {"epsilon", 1e-5, "J", 0.0, inf, true, "well depth eps"},
        {"cutoff", 2.5, "sigma", 1.2, inf, false, "cutoff radius r_c in sigmas"}};
  }
  explicit LennardJones(const ParamValues& v)
      : mass_(param(v, "particle_mass")),
        sigma_(param(v, "sigma")),
        eps_(param(v, "epsilon")),
        rc_(param(v, "cutoff") * sigma_) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return float(rc_); }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override {
    ScopedTimer t(profile, "lennard_jones.force");
    HWY_DYNAMIC_DISPATCH(Pass)(p, grid, schedule_, constants(), finish);
  }
  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p) const override {
    ReferenceState s(p);
    HWY_DYNAMIC_DISPATCH(Reference)(s, constants());
    return s.accelerations();
  }
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override {
    auto u = [&](double r2) {
      const double s6 = std::pow(sigma_ * sigma_ / r2, 3);
      return 4 * eps_ * s6 * (s6 - 1);
    };
    const double shift = u(rc_ * rc_);
    return sum_over_pairs(p, grid, float(rc_ * rc_), [&](double r2) { return u(r2) - shift; });
  }
  // Gershgorin: omega^2 <= 2 sum_j k_j / M over at most 12 neighbours, each no closer than 0.9 of the
  // minimum 2^(1/6) sigma, where U'' = 386 eps / sigma^2; and no particle moving more than sigma / 20 a step.
  double stable_dt(const StateBounds& b) const override {
    const double dt = 2.0 / std::sqrt(2.0 * 12.0 * 386.0 * eps_ / (sigma_ * sigma_) / mass_);
    return b.max_speed > 0.0 ? std::min(dt, 0.05 * sigma_ / b.max_speed) : dt;
  }
  bool stable_dt_needs_acceleration() const override { return false; }

 private:
  Constants constants() const {
    return {float(rc_ * rc_), float(1e-4 * sigma_ * sigma_), float(sigma_ * sigma_),
            float(24 * eps_ / mass_)};
  }
  double mass_, sigma_, eps_, rc_;
  LayerSchedule schedule_;
};

// The test scene (forcelab check, the stability map): 512 particles near the potential's minimum, jittered
// by 5% of the spacing, free in zero gravity.
constexpr const char* kTestScene = R"(
[simulation]
dt = 0.0001
steps = 100
[domain]
min = [0, 0, 0]
max = [0.06, 0.06, 0.06]
gravity = [0, 0, 0]
[walls]
enabled = false
[[block]]
min = [0.015, 0.015, 0.015]
count = [8, 8, 8]
spacing = 0.0036535
jitter = 0.05
)";
}  // namespace lennard_jones

FORCELAB_PLUGIN(registry) {
  forcelab::ModelTesting testing;
  testing.scene = lennard_jones::kTestScene;
  testing.stiffness = "epsilon";
  testing.stability_stiffnesses = {0.5e-5, 1e-5, 2e-5};
  testing.lengths = {"sigma"};
  registry.add(forcelab::model_entry<lennard_jones::LennardJones>(
      "Lennard-Jones 12-6, truncated and shifted at the cutoff (a plug-in)", testing));
}
#endif  // HWY_ONCE
