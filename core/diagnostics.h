#pragma once
// Whole-system observables, summed in double in memory order (the grid's canonical order), so they too are
// identical for any thread count.
#include <array>

#include "core/particle_set.h"

namespace forcelab {

struct Diagnostics {
  double kinetic_energy = 0.0;                                      // J, sum 1/2 M |v|^2
  std::array<double, 3> momentum{};                                 // kg m/s, sum M v
  double max_speed = 0.0;                                           // m/s
  double min_density = 0.0, mean_density = 0.0, max_density = 0.0;  // kg/m^3; 0 without a density column
};

Diagnostics measure(const ParticleSet& p, double particle_mass);

}  // namespace forcelab
