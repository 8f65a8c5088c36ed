// lennard_jones: the Lennard-Jones 12-6 pair potential, truncated and shifted at the cutoff r_c, as a
// forcelab plug-in built outside forcelab's tree (README "Writing a model"). For r < r_c:
//   U(r) = 4 eps [(sigma/r)^12 - (sigma/r)^6] - U_12-6(r_c),   a_i = (1/M) sum_j 24 eps / r^2
//          [2 (sigma/r)^12 - (sigma/r)^6] (x_i - x_j)
#include "engine/model.h"  // compiles this file once per SIMD target

FORCELAB_MODEL_BEGIN(lennard_jones)

// One pair: i's acceleration, and the pair's energy U(r).
struct Kernel {
  static constexpr int kInputs = 0, kOutputs = 3;  // reads positions only, sums an acceleration
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  // r_c^2; 1e-4 sigma^2 (closer pairs are skipped: no force is finite there); sigma^2; 24 eps / M; 4 eps;
  // the shift U_12-6(r_c)
  float cutoff2, min_r2, sigma2, scale, four_eps, shift;
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out, V& energy) const {
    const V s2 = sigma2 / p.r2, s6 = s2 * s2 * s2;
    const V f = scale * s6 * MulAdd(2.0f, s6, -1.0f) / p.r2;  // > 0: repulsive, along x_i - x_j
    out[0] = -f * p.dx, out[1] = -f * p.dy, out[2] = -f * p.dz;
    energy = MulAdd(four_eps * s6, s6 - 1.0f, -shift);
  }
};

class LennardJones final : public ForceModel {
 public:
  static constexpr std::string_view kName = "lennard_jones",
                                    kDescription = "Lennard-Jones 12-6, truncated and shifted (a plug-in)";
  static std::vector<ParamSpec> parameters() {
    return {{"particle_mass", 0.00005, "kg", 0.0, kInf, true, "mass M of every particle"},
            {"sigma", 0.0032548, "m", 0.0, kInf, true, "length sigma (nearest neighbours at 2^(1/6) sigma)"},
            {"epsilon", 1e-5, "J", 0.0, kInf, true, "well depth eps"},
            {"cutoff", 2.5, "sigma", 1.2, kInf, false, "cutoff radius r_c in sigmas"}};
  }
  // 500 particles on a face-centred cubic lattice at the potential's minimum, jittered by 5% of the spacing.
  static ModelTesting testing() {
    ModelTesting t(free_block_scene(5, std::sqrt(2.0) * 0.0036535, "fcc", 0.05, 1e-4));
    t.stiffness = "epsilon", t.stability_stiffnesses = {0.5e-5, 1e-5, 2e-5}, t.lengths = {"sigma"};
    return t;
  }
  explicit LennardJones(const ParamValues& v) {
    mass_ = param(v, "particle_mass"), sigma_ = param(v, "sigma"), eps_ = param(v, "epsilon");
    rc_ = param(v, "cutoff") * sigma_;
  }

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return float(rc_); }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override {
    ScopedTimer t(profile, "lennard_jones.force");
    engine::acceleration_pass(grid, schedule_, kernel(), p, finish);
  }
  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p,
                                                             const UniformGrid& grid) const override {
    return engine::reference_accelerations(kernel(), p, grid);
  }
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override {
    return engine::pair_energy(kernel(), p, grid);
  }
  // Gershgorin: omega^2 <= 2 sum_j k_j / M over the 12 neighbours, each no closer than 0.9 of the
  // minimum 2^(1/6) sigma, where U'' = 386 eps / sigma^2; and no particle moving more than sigma / 20 a step.
  double stable_dt(const StateBounds& b) const override {
    const double dt = 2.0 / std::sqrt(2.0 * 12.0 * 386.0 * eps_ / (sigma_ * sigma_) / mass_);
    return b.max_speed > 0.0 ? std::min(dt, 0.05 * sigma_ / b.max_speed) : dt;
  }

 private:
  Kernel kernel() const {
    const double s2 = sigma_ * sigma_, s6 = std::pow(s2 / (rc_ * rc_), 3);
    return {float(rc_ * rc_),         float(1e-4 * s2), float(s2),
            float(24 * eps_ / mass_), float(4 * eps_),  float(4 * eps_ * s6 * (s6 - 1))};
  }
  double mass_, sigma_, eps_, rc_;
  LayerSchedule schedule_;
};

FORCELAB_PLUGIN_MODEL(lennard_jones, LennardJones)
