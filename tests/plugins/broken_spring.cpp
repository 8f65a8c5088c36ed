// A deliberately broken model, which `forcelab check` must fail: pair springs U = k (r_c - r)^2 / 2 for
// r < r_c, whose kernel has the z component of the force with the wrong sign. Still equal and opposite,
// deterministic and the same on every target: only the energy gradient (and what follows from it) can
// tell.
#include "engine/model.h"

FORCELAB_MODEL_BEGIN(broken_spring)

struct Kernel {
  static constexpr int kInputs = 0, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  float cutoff2, min_r2, rc, k, k_joules;  // r_c^2, (1e-6 r_c)^2, r_c, k / M, k
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out, V& energy) const {
    const V r = Sqrt(p.r2);
    const V f = k * (rc - r) / r;  // the spring pushes i away from j: a_i = -f (x_j - x_i)
    out[0] = -f * p.dx, out[1] = -f * p.dy, out[2] = f * p.dz;  // the sign error
    energy = 0.5f * k_joules * (rc - r) * (rc - r);
  }
};

class BrokenSpring final : public ForceModel {
 public:
  static constexpr std::string_view kName = "broken_spring",
                                    kDescription = "a pair spring with a sign error (for tests)";
  static std::vector<ParamSpec> parameters() {
    return {{"particle_mass", 0.00005, "kg", 0.0, 1.0, true, "mass"},
            {"stiffness", 50.0, "N/m", 0.0, 1e9, true, "k"},
            {"radius", 0.0045, "m", 0.0, 1.0, true, "r_c"}};
  }
  static ModelTesting testing() { return ModelTesting(free_block_scene(6, 0.0036, "cubic", 0.0, 1e-4)); }
  explicit BrokenSpring(const ParamValues& v)
      : mass_(param(v, "particle_mass")), k_(param(v, "stiffness")), rc_(param(v, "radius")) {}
  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return float(rc_); }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile&, const Finish& finish) override {
    engine::acceleration_pass(grid, schedule_, kernel(), p, finish);
  }
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override {
    return engine::pair_energy(kernel(), p, grid);
  }
  double stable_dt(const StateBounds&) const override { return 2.0 / std::sqrt(2.0 * 12.0 * k_ / mass_); }
  bool stable_dt_needs_acceleration() const override { return false; }

 private:
  Kernel kernel() const {
    return {float(rc_ * rc_), float(1e-12 * rc_ * rc_), float(rc_), float(k_ / mass_), float(k_)};
  }
  double mass_, k_, rc_;
  LayerSchedule schedule_;
};

FORCELAB_PLUGIN_MODEL(broken_spring, BrokenSpring)
