#pragma once
// spring_mass: the seed's single-pass particle model, the contact law of the well-known CUDA particles
// sample. For each neighbour j closer than d0 = 2 * particle_radius, with d = |x_j - x_i|,
// n = (x_j - x_i)/d, v_rel = v_j - v_i and v_t = v_rel - (v_rel . n) n:
//   a_i = (1/M) sum_j [ -k (d0 - d) n + c v_rel + s v_t + alpha (x_j - x_i) ]
// Every term is antisymmetric in (i, j), so the internal forces sum to zero. A pair closer than 1e-6 d0 is
// skipped (its normal is undefined).
#include <string_view>
#include <vector>

#include "core/force_model.h"
#include "core/parameters.h"

namespace forcelab {

class SpringMass final : public ForceModel {
 public:
  static constexpr std::string_view kName = "spring_mass";
  static std::vector<ParamSpec> parameters();

  explicit SpringMass(const ParamValues& values);

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return 2.0f * radius_; }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile) override;
  double stable_dt(const StateBounds& b) const override;
  bool stable_dt_needs_acceleration() const override { return false; }
  // Sum over pairs in contact of U(d) = k (d0 - d)^2 / 2 + alpha (d^2 - d0^2) / 2, whose force is the
  // spring and the cohesion, and which is 0 at d0 as it is beyond; the dashpots only dissipate.
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override;

 private:
  template <bool kShear, bool kAttraction>
  void contact_pass(ParticleSet& p, const UniformGrid& grid) const;

  float mass_, radius_, stiffness_, damping_, shear_, attraction_;
};

}  // namespace forcelab
