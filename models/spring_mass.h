#pragma once
// spring_mass: the seed's single-pass particle model, the contact law of the well-known CUDA particles
// sample. For each neighbour j closer than d0 = 2 * particle_radius, with d = |x_j - x_i|,
// n = (x_j - x_i)/d, v_rel = v_j - v_i and v_t = v_rel - (v_rel . n) n:
//   a_i = (1/M) sum_j [ -k (d0 - d) n + c v_rel + s v_t + alpha (x_j - x_i) ]
// Every term is antisymmetric in (i, j), so the internal forces sum to zero. A pair closer than 1e-6 d0 is
// skipped (its normal is undefined).
#include <cstdint>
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
  // The contact list's margin: the grid's cells then last as long as a list made at their build (both
  // until some particle has moved margin/2), where without a skin they go stale, and take the list with
  // them, as soon as one particle crosses a cell face, which on a lattice at rest is within a few steps.
  float default_skin() const override { return kListMargin; }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override;
  double stable_dt(const StateBounds& b) const override;
  bool stable_dt_needs_acceleration() const override { return false; }
  // Sum over pairs in contact of U(d) = k (d0 - d)^2 / 2 + alpha (d^2 - d0^2) / 2, whose force is the
  // spring and the cohesion, and which is 0 at d0 as it is beyond; the dashpots only dissipate.
  std::optional<double> potential_energy(const ParticleSet& p, const UniformGrid& grid) const override;

 private:
  // How much farther than d0 the contact list reaches (a fraction of d0): the list holds until a particle
  // has moved half of it. Larger lists last longer and cost more per step.
  static constexpr float kListMargin = 0.1f;

  // Where a pass takes each particle's contact candidates from: the grid's ranges, the ranges while
  // listing those within d0 + margin, or that list.
  enum class Candidates { kRanges, kRangesListed, kList };
  template <bool kShear, bool kAttraction, Candidates kFrom>
  void contact_pass(ParticleSet& p, const UniformGrid& grid, const Finish& finish);
  bool list_holds(const ParticleSet& p, const UniformGrid& grid) const;

  float mass_, radius_, stiffness_, damping_, shear_, attraction_;
  // The contact list (contact_pass): per layer of grid cells, and where it was made.
  std::vector<std::vector<std::uint32_t>> layers_;
  std::vector<float> listed_x_, listed_y_, listed_z_;
  // The sums of each particle's pairs with the layer of cells below its own (contact_pass).
  std::vector<float> below_x_, below_y_, below_z_;
  std::uint64_t listed_generation_ = 0;     // the grid's when listed, 0: no list
  bool listed_at_build_ = false;            // made where its grid was built, the skin <= the margin
  std::uint64_t evaluated_generation_ = 0;  // the grid's at the last evaluation
  long list_reads_ = -1;                    // passes that read the last list; -1: none made yet
};

}  // namespace forcelab
