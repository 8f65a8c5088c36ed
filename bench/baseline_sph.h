#pragma once
// The straightforward version of the seed's Algorithm 12, kept as the baseline that every optimisation of
// the sph model is measured against: cell = h, a serial counting sort into the seed's F and L arrays, and
// for each particle the 27 neighbour cells scanned one by one with a branch per candidate. Same equations,
// parameters and OpenMP parallel loops over particles as models/sph; none of its tricks (no tiles, no
// vectorised pair loop, no parallel sort).
//
// Its loops are compiled once per SIMD target with that target's compiler flags (Highway's
// foreach_target.h, as the engine's pair loops are), and each step runs them on the target the engine runs
// on (choose_simd_target, `--simd`), so that a target's engine is compared with code the compiler made for
// the same instructions. Portable::kYes runs them as compiled for the build's own flags instead, the code a
// plain build of this loop would give (SSE2 on x86-64 unless FORCELAB_NATIVE).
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
  enum class Portable { kNo, kYes };
  BaselineSph(const ParamValues& sph_parameters, const Vec3f& box_min, const Vec3f& box_max,
              Portable portable = Portable::kNo);

  std::string_view name() const override { return "sph_baseline"; }
  double particle_mass() const override { return s_.mass; }
  float interaction_radius() const override { return 0.0f; }
  void attach(ParticleSet& p) override;
  void compute(ParticleSet& p, const UniformGrid& unused, Profile& profile, const Finish& finish) override;
  // The same equations, so the same limits as models/sph (the run guard checks every step against them).
  double stable_dt(const StateBounds& b) const override { return limits_->stable_dt(b); }
  bool stable_dt_needs_acceleration() const override { return limits_->stable_dt_needs_acceleration(); }

  // What the loops read and write (baseline_sph.cpp).
  struct State {
    float mass, rest_density, rest_pressure, gas_stiffness, h, viscosity;
    Vec3f min;
    int n[3];
    std::vector<std::int32_t> first, last;  // the seed's F and L; an empty cell has last < first
    std::vector<std::uint32_t> cell, order;
    std::size_t density = 0, pressure = 0;  // the columns
  };

 private:
  std::unique_ptr<ForceModel> limits_;  // an sph model of the same parameters
  State s_;
  Portable portable_;
};

}  // namespace forcelab::bench
