#pragma once
// Whole-system observables of the fluid particles (boundary particles do not move: Kind), summed in double
// in memory order (the grid's canonical order), so they too are identical for any thread count.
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

// A diagnostics row, as --diagnostics writes it and the Python module's diagnostics() returns it: its
// columns, each with the significant digits it is written with (0: an integer), and one row's values.
struct DiagnosticsColumn {
  const char* name;
  int digits;
};
inline constexpr std::array<DiagnosticsColumn, 11> kDiagnosticsColumns = {{{"step", 0},
                                                                           {"time", 17},
                                                                           {"dt", 9},
                                                                           {"kinetic_energy", 17},
                                                                           {"momentum_x", 17},
                                                                           {"momentum_y", 17},
                                                                           {"momentum_z", 17},
                                                                           {"max_speed", 9},
                                                                           {"min_density", 9},
                                                                           {"mean_density", 9},
                                                                           {"max_density", 9}}};
using DiagnosticsRow = std::array<double, kDiagnosticsColumns.size()>;
inline DiagnosticsRow diagnostics_row(long step, double time, double dt, const Diagnostics& d) {
  return {double(step),  time,          dt,          d.kinetic_energy, d.momentum[0],
          d.momentum[1], d.momentum[2], d.max_speed, d.min_density,    d.mean_density,
          d.max_density};
}

}  // namespace forcelab
