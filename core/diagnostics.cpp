#include "core/diagnostics.h"

#include <algorithm>
#include <cmath>

namespace forcelab {

Diagnostics measure(const ParticleSet& p, double mass) {
  Diagnostics d;
  const std::size_t n = p.size();
  double v2max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double vx = p.vx[i], vy = p.vy[i], vz = p.vz[i];
    const double v2 = vx * vx + vy * vy + vz * vz;
    d.kinetic_energy += v2;
    d.momentum[0] += vx;
    d.momentum[1] += vy;
    d.momentum[2] += vz;
    v2max = std::max(v2max, v2);
  }
  d.kinetic_energy *= 0.5 * mass;
  for (auto& m : d.momentum) m *= mass;
  d.max_speed = std::sqrt(v2max);
  const std::size_t h = p.find_column("density");
  if (h != ParticleSet::npos && n > 0) {
    const auto rho = p.column(h);
    const auto [lo, hi] = std::minmax_element(rho.begin(), rho.end());
    d.min_density = *lo;
    d.max_density = *hi;
    double sum = 0.0;
    for (float r : rho) sum += r;
    d.mean_density = sum / double(n);
  }
  return d;
}

}  // namespace forcelab
