#pragma once
// spring_mass: the seed's single-pass particle model, the contact law of the well-known CUDA particles
// sample. For each neighbour j closer than d0 = 2 * particle_radius, with d = |x_j - x_i|,
// n = (x_j - x_i)/d, v_rel = v_j - v_i and v_t = v_rel - (v_rel . n) n:
//   a_i = (1/M) sum_j [ -k (d0 - d) n + c v_rel + s v_t + alpha (x_j - x_i) ]
// Every term is antisymmetric in (i, j), so the internal forces sum to zero. A pair closer than 1e-6 d0 is
// skipped (its normal is undefined). Its potential energy, the sum over pairs in contact of
//   U(d) = k (d0 - d)^2 / 2 + alpha (d^2 - d0^2) / 2,
// whose force is the spring and the cohesion, is 0 at d0 as it is beyond; the dashpots only dissipate.
// Every parameter's unit and default: `forcelab list`.
#include "core/registry.h"

namespace forcelab {

// The model's registry entry (models/builtin.cpp).
ModelEntry spring_mass_entry();

}  // namespace forcelab
