#pragma once
// External accelerations, added after the model's: uniform gravity, and the domain box's walls as penalty
// springs, on the faces across each axis that has them (walls.enabled). A particle that has crossed a wall by
// depth d > 0 gets, along the wall's inward normal,
//   a = k_w d - c_w v_n       (k_w: stiffness [1/s^2], c_w: damping [1/s], v_n: velocity along the normal)
// Only the terms a scene enables do any work.
#include <array>

#include "core/particle_set.h"

namespace forcelab {

struct External {
  Vec3f gravity{0.0f, 0.0f, 0.0f};  // m/s^2
  std::array<bool, 3> walls{};      // per axis: walls on the two faces across it
  std::array<bool, 3> periodic{};   // per axis: the box wraps (the grid's; never with walls)
  float wall_stiffness = 0.0f;      // 1/s^2
  float wall_damping = 0.0f;        // 1/s
  bool wall_particles = false;  // the walls also count as boundary particles in the model (walls.particles)
  Vec3f box_min{}, box_max{};   // m
  // kinds.boundary_mass: the mass of a boundary particle [kg]; 0: the model's particle mass (the scene's
  // setting, carried here to the model with the walls' own: ForceModel::attach_walls).
  double boundary_mass = 0.0;

  bool has_gravity() const { return gravity[0] != 0.0f || gravity[1] != 0.0f || gravity[2] != 0.0f; }
  bool any_walls() const { return walls[0] || walls[1] || walls[2]; }
  bool active() const { return has_gravity() || any_walls(); }
};

void add_external(ParticleSet& p, const External& e);
// The same for particles [begin, end) only.
void add_external(ParticleSet& p, const External& e, std::size_t begin, std::size_t end);

// Potential energy [J] of these accelerations for particles of this mass: M k_w d^2 / 2 per wall crossed
// by d, and -M g . (x - c) for gravity, with c the corner of the domain box furthest along g, so that it is
// positive inside the box. Summed in memory order, over the fluid particles (Kind: the others do not
// move). (The walls' damping only dissipates.)
double external_potential_energy(const ParticleSet& p, const External& e, double mass);

}  // namespace forcelab
