#include "core/diagnostics.h"

#include <algorithm>
#include <cmath>

namespace forcelab {

Diagnostics measure(const ParticleSet& p, double mass) {
  Diagnostics d;
  const std::size_t n = p.size(), kinds = p.kinds();
  const float* kind = kinds == ParticleSet::npos ? nullptr : p.column(kinds).data();
  auto fluid = [&](std::size_t i) { return !kind || kind[i] == float(std::uint8_t(Kind::kFluid)); };
  double v2max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fluid(i)) continue;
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
  if (h == ParticleSet::npos) return d;
  const auto rho = p.column(h);
  double sum = 0.0, count = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fluid(i)) continue;
    d.min_density = count == 0.0 ? rho[i] : std::min(d.min_density, double(rho[i]));
    d.max_density = count == 0.0 ? rho[i] : std::max(d.max_density, double(rho[i]));
    sum += rho[i];
    count += 1.0;
  }
  if (count > 0.0) d.mean_density = sum / count;
  return d;
}

}  // namespace forcelab
