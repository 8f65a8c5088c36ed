#pragma once
// sph: the seed's two-pass SPH water model (Algorithm 12, Table 6.2).
//
// Pass 1, over all j with r = |x_i - x_j| < h, j = i included:
//   rho_i = max(1, M * 315/(64 pi h^9) * sum_j (h^2 - r^2)^3)
//   p_i   = max(pressure_floor, p_rest + k_gas (rho_i - rho_rest))    (no floor by default)
// Pass 2, over j != i with r < h:
//   a_i = M sum_j [ (p_i/rho_i^2 + p_j/rho_j^2) 45/(pi h^6) (h - r)^2 (x_i - x_j)/r
//                 + mu (v_j - v_i)/(rho_i rho_j) 45/(pi h^6) (h - r) ]
// r is taken as at least 1e-6 h, so two coincident particles, whose direction is undefined, exert no
// pressure on each other.
//
// Walls (walls.particles = true): each face of the domain box within h of particle i stands for boundary
// particles filling the half space beyond it at rho_rest (Akinci et al. 2012, in the limit of a full
// layer; kernels::wall_density_share, wall_gradient), at distance d = t h:
//   rho_i += rho_rest sum_faces wall_density_share(t)
//   a_i   += 2 p_i / rho_i^2 rho_rest sum_faces wall_gradient(t, h) n_face   (n into the fluid)
// the wall's pressure mirrored from i's (p_b = p_i) in pass 2's symmetric pressure term. The penalty walls
// stay; where two faces meet, the quarter space beyond both is counted twice.
#include <string_view>
#include <vector>

#include "core/force_model.h"
#include "core/model_testing.h"
#include "core/parameters.h"
#include "engine/layer_schedule.h"

namespace forcelab {

// What the two passes (compiled once per SIMD target in sph.cpp) read and write.
struct SphPassData {
  const float *x, *y, *z, *vx, *vy, *vz;
  float *density, *pressure, *ax, *ay, *az;
  float *pressure_term, *inv_density;  // pass 1 for pass 2: p_i/rho_i^2 M 45/(pi h^6), 1/rho_i
  std::size_t n;
  float h, density_scale, pressure_scale, rest_pressure, pressure_floor, gas_stiffness, rest_density,
      viscosity_scale;  // M 45/(pi h^6) times the viscosity mu
  // The domain box's walls as boundary particles (walls.particles): their density and pressure terms.
  bool wall_particles;
  float box_min[3], box_max[3];
};

class Sph final : public ForceModel {
 public:
  static constexpr std::string_view kName = "sph";
  static std::vector<ParamSpec> parameters();
  static ModelTesting testing();

  explicit Sph(const ParamValues& values);

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return h_; }
  int grid_split_x() const override { return 3; }  // rows of 2.33 h: measured faster than 1, 2 or 4
  void attach(ParticleSet& p) override;
  // walls.particles: the box's walls count in density and pressure (sph.h's "Walls").
  void attach_walls(const External& e) override;
  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override;
  double stable_dt(const StateBounds& b) const override;
  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p) const override;

 private:
  // The passes' constants (their columns unset).
  SphPassData constants() const;

  float mass_, rest_density_, rest_pressure_, pressure_floor_, gas_stiffness_, h_, viscosity_;
  std::size_t density_ = ParticleSet::npos, pressure_ = ParticleSet::npos;
  bool wall_particles_ = false;
  Vec3f box_min_{}, box_max_{};
  // Written by pass 1 for pass 2, in the particles' order (4 bytes per particle each, plus the slack).
  std::vector<float> pressure_term_;  // p_i / rho_i^2 times M 45/(pi h^6)
  std::vector<float> inv_density_;    // 1 / rho_i
  LayerSchedule schedule_;            // both passes': they spread over the layers alike
};

}  // namespace forcelab
