// A deliberately broken model, which `forcelab check` must fail: pair springs U = k (r_c - r)^2 / 2 for
// r < r_c, whose kernel has the z component of the force with the wrong sign. Still equal and opposite,
// deterministic and the same on every target: only the energy gradient (and what follows from it) can
// tell.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "tests/plugins/broken_spring.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include "engine/pair_loop-inl.h"

#ifndef BROKEN_SPRING_CONSTANTS  // once, not per target: the exported pass takes them
#define BROKEN_SPRING_CONSTANTS
namespace broken {
struct Constants {
  float cutoff2, min_r2, rc, k;  // r_c^2, (1e-6 r_c)^2, r_c, k / M
};
}  // namespace broken
#endif

HWY_BEFORE_NAMESPACE();
namespace broken::HWY_NAMESPACE {
using namespace forcelab::HWY_NAMESPACE;
using forcelab::Share;

struct Kernel : Constants {
  static constexpr int kInputs = 0, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  template <class V>
  void operator()(const forcelab::Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V r = Sqrt(p.r2);
    const V f = k * (rc - r) / r;  // the spring pushes i away from j: a_i = -f (x_j - x_i)
    out[0] = -f * p.dx, out[1] = -f * p.dy, out[2] = f * p.dz;  // the sign error
  }
};

void Pass(forcelab::ParticleSet& p, const forcelab::UniformGrid& grid, forcelab::LayerSchedule& schedule,
          const Constants& c, const forcelab::Finish& finish) {
  engine::block_pass(grid, schedule, Kernel{c},
                     forcelab::PassColumns<0, 3>{
                         p.x.data(), p.y.data(), p.z.data(), {}, {p.ax.data(), p.ay.data(), p.az.data()}},
                     p.size(), forcelab::LayerSchedule::NoRange{}, &finish);
}
}  // namespace broken::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include "core/plugin.h"
#include "engine/pair_sum.h"

namespace broken {
HWY_EXPORT(Pass);
using namespace forcelab;

class BrokenSpring final : public ForceModel {
 public:
  static constexpr std::string_view kName = "broken_spring";
  static std::vector<ParamSpec> parameters() {
    return {{"particle_mass", 0.00005, "kg", 0.0, 1.0, true, "mass"},
            {"stiffness", 50.0, "N/m", 0.0, 1e9, true, "k"},
            {"radius", 0.0045, "m", 0.0, 1.0, true, "r_c"}};
  }
  explicit BrokenSpring(const ParamValues& v)
      : mass_(param(v, "particle_mass")), k_(param(v, "stiffness")), rc_(param(v, "radius")) {}
  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return float(rc_); }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile&, const Finish& finish) override {
    const Constants c{float(rc_ * rc_), float(1e-12 * rc_ * rc_), float(rc_), float(k_ / mass_)};
    HWY_DYNAMIC_DISPATCH(Pass)(p, grid, schedule_, c, finish);
  }
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override {
    return sum_over_pairs(p, grid, float(rc_ * rc_), [&](double r2) {
      const double s = rc_ - std::sqrt(r2);
      return 0.5 * k_ * s * s;
    });
  }
  double stable_dt(const StateBounds&) const override { return 2.0 / std::sqrt(2.0 * 12.0 * k_ / mass_); }
  bool stable_dt_needs_acceleration() const override { return false; }

 private:
  double mass_, k_, rc_;
  LayerSchedule schedule_;
};
}  // namespace broken

FORCELAB_PLUGIN(registry) {
  forcelab::ModelTesting testing;
  testing.scene = R"(
[simulation]
dt = 0.0001
steps = 10
[domain]
min = [0, 0, 0]
max = [0.05, 0.05, 0.05]
[[block]]
min = [0.01, 0.01, 0.01]
count = [6, 6, 6]
spacing = 0.0036
)";
  registry.add(
      forcelab::model_entry<broken::BrokenSpring>("a pair spring with a sign error (for tests)", testing));
}
#endif  // HWY_ONCE
