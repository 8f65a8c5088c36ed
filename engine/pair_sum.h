#pragma once
// The sum of a pair function over every pair within a cutoff, in double precision: a model's potential
// energy (ForceModel::potential_energy), for instance. Each pair is met once, by the earlier particle in
// memory order, whose partial sum takes it; the partial sums are then added in memory order, so the total
// is the same for any thread count.
#include <cstdint>
#include <vector>

#include "core/particle_set.h"
#include "engine/layer_schedule.h"
#include "grid/uniform_grid.h"

namespace forcelab {

// term(r2) for every pair with r^2 < cutoff2 (r^2 in float, as the passes compute it); the grid must be
// built on these positions, or within its skin of them.
template <class Term>
double sum_over_pairs(const ParticleSet& p, const UniformGrid& grid, float cutoff2, Term&& term) {
  std::vector<double> partial(p.size(), 0.0);
  LayerSchedule schedule;
  schedule.for_each_cell_in_layers(grid, [&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
      double sum = 0.0;
      grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
        for (std::uint32_t j = jb; j < je; ++j) {
          const float dx = p.x[j] - xi, dy = p.y[j] - yi, dz = p.z[j] - zi;
          const float r2 = dx * dx + dy * dy + dz * dz;
          if (r2 < cutoff2) sum += term(double(r2));
        }
      });
      partial[i] = sum;
    }
  });
  double total = 0.0;
  for (double v : partial) total += v;
  return total;
}

}  // namespace forcelab
