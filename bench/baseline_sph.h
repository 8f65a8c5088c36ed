#pragma once
// The straightforward version of the seed's Algorithm 12, kept as the baseline that every optimisation of
// the sph model is measured against: cell = h, a serial counting sort into the seed's F and L arrays, and
// for each particle the 27 neighbour cells scanned one by one with a branch per candidate. Same equations,
// parameters and OpenMP parallel loops over particles as models/sph; none of its tricks (no tiles, no
// vectorised pair loop, no parallel sort).
//
// It sorts the particles itself, so it reports interaction_radius() = 0 and Simulation builds no grid for
// it; its own sort is timed as "grid".
#include <cstdint>
#include <memory>
#include <vector>

#include "core/force_model.h"
#include "core/parameters.h"
#include "models/sph.h"

namespace forcelab::bench {

class BaselineSph final : public ForceModel {
 public:
  BaselineSph(const ParamValues& sph_parameters, const Vec3f& box_min, const Vec3f& box_max);

  std::string_view name() const override { return "sph_baseline"; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return 0.0f; }
  void attach(ParticleSet& p) override;
  void compute(ParticleSet& p, const UniformGrid& unused, Profile& profile, const Finish& finish) override;
  // The same equations, so the same limits as models/sph (the run guard checks every step against them).
  double stable_dt(const StateBounds& b) const override { return limits_->stable_dt(b); }
  bool stable_dt_needs_acceleration() const override { return limits_->stable_dt_needs_acceleration(); }

 private:
  int cell(float v, int axis) const;
  void sort(ParticleSet& p);

  std::unique_ptr<ForceModel> limits_;  // an sph model of the same parameters
  float mass_, rest_density_, rest_pressure_, gas_stiffness_, h_, viscosity_;
  Vec3f min_;
  int n_[3];
  std::vector<std::int32_t> first_, last_;  // the seed's F and L; an empty cell has last < first
  std::vector<std::uint32_t> cell_, order_;
  std::size_t density_ = 0, pressure_ = 0;
};

}  // namespace forcelab::bench
