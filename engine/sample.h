#pragma once
// A model's interpolation for probes (ForceModel::sample) from its own kernel: the fluid particles j
// within the kernel's reach of x, each weighed by weight(j, r2) = V_j W(|x - x_j|), V_j = M / rho_j, the
// fields Shepard-normalised by the fluid fraction (FieldSample).
#include <span>

#include "core/force_model.h"
#include "grid/uniform_grid.h"

namespace forcelab {

template <class Weight>
FieldSample shepard_sample(const ParticleSet& p, const UniformGrid& grid, const Vec3f& x, float reach2,
                           std::span<const float> density, std::span<const float> pressure, Weight&& weight) {
  const float* kind = p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
  FieldSample s;
  grid.for_each_near(p, x, reach2, [&](std::uint32_t j, float, float, float, float r2) {
    if (kind && kind[j] != float(std::uint8_t(Kind::kFluid))) return;
    const double w = weight(j, r2);
    s.fraction += w, s.density += w * density[j], s.pressure += w * pressure[j];
    s.velocity[0] += w * p.vx[j], s.velocity[1] += w * p.vy[j], s.velocity[2] += w * p.vz[j];
  });
  if (s.fraction > 0.0) {
    s.density /= s.fraction, s.pressure /= s.fraction;
    for (double& v : s.velocity) v /= s.fraction;
  }
  return s;
}

}  // namespace forcelab
