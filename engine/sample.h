#pragma once
// A model's interpolation for probes (ForceModel::sample) from its own kernel: the fluid particles j
// within the kernel's reach of x, each weighed by weight(j, r2) = V_j W(|x - x_j|), V_j = M / rho_j, the
// fields Shepard-normalised by the fluid fraction (FieldSample). With wall_pressure, the pressure is
// normalised over the boundary particles too, each weighed alike: at a wall, where a model's boundary
// particles carry the pressure that holds the fluid off (the dynamic boundary condition), the fluid alone
// stands a kernel's reach away and its few particles there would each count whole.
#include <span>

#include "core/force_model.h"
#include "grid/uniform_grid.h"

namespace forcelab {

template <class Weight>
FieldSample shepard_sample(const ParticleSet& p, const UniformGrid& grid, const Vec3f& x, float reach2,
                           std::span<const float> density, std::span<const float> pressure, Weight&& weight,
                           bool wall_pressure = false) {
  const float* kind = p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
  FieldSample s;
  double all = 0.0;  // with wall_pressure, the fluid's and the boundary's sum of V_j W
  grid.for_each_near(p, x, reach2, [&](std::uint32_t j, float, float, float, float r2) {
    const bool fluid = !kind || kind[j] == float(std::uint8_t(Kind::kFluid));
    if (!fluid && !wall_pressure) return;
    const double w = weight(j, r2);
    all += w, s.pressure += w * pressure[j];
    if (!fluid) return;
    s.fraction += w, s.density += w * density[j];
    s.velocity[0] += w * p.vx[j], s.velocity[1] += w * p.vy[j], s.velocity[2] += w * p.vz[j];
  });
  s.pressure = s.fraction > 0.0 ? s.pressure / all : 0.0;  // none where there is no fluid
  if (s.fraction > 0.0) {
    s.density /= s.fraction;
    for (double& v : s.velocity) v /= s.fraction;
  }
  return s;
}

}  // namespace forcelab
