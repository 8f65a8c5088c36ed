#pragma once
// The three SPH smoothing kernels of the seed (Mueller et al. 2003), support radius h: their constant
// coefficients, which the passes (models/sph.cpp) multiply once per particle, not once per pair, and the
// walls' closed forms. The factors of r themselves are written in the passes' kernels.
#include <algorithm>
#include <cmath>
#include <numbers>

namespace forcelab::kernels {

// W_poly6(r) = 315 / (64 pi h^9) (h^2 - r^2)^3          (density)
inline double poly6_coefficient(double h) {
  return 315.0 / (64.0 * std::numbers::pi * std::pow(h, 9));
}

// grad W_spiky(r_vec) = -45 / (pi h^6) (h - r)^2 r_vec / r   (pressure)
inline double spiky_gradient_coefficient(double h) {
  return 45.0 / (std::numbers::pi * std::pow(h, 6));
}

// lap W_viscosity(r) = 45 / (pi h^6) (h - r)               (viscosity)
inline double viscosity_laplacian_coefficient(double h) {
  return 45.0 / (std::numbers::pi * std::pow(h, 6));
}

// A wall as a continuum of boundary particles at the rest density: the limit of Akinci et al.'s (2012)
// boundary volumes for a full layer, integrated in closed form over the half space beyond a plane at
// distance d = t h (0 <= t <= 1) from a particle.
//   wall_density_share(t) = integral of W_poly6 over that half space = 1/2 - 315/256 (t - 4/3 t^3 +
//                           6/5 t^5 - 4/7 t^7 + t^9 / 9): 1/2 on the plane, 0 at t = 1;
//   wall_gradient(t, h)   = |integral of grad W_spiky over it| = 3 / (2 h) (1 - t)^4 (1 + 4 t), along the
//                           plane's normal.
inline float wall_density_share(float t) {
  const float t2 = t * t;
  return 0.5f - (315.0f / 256.0f) * t *
                    (1.0f + t2 * (-4.0f / 3.0f + t2 * (6.0f / 5.0f + t2 * (-4.0f / 7.0f + t2 / 9.0f))));
}
inline float wall_gradient(float t, float h) {
  const float u = 1.0f - t;
  return 1.5f / h * (u * u) * (u * u) * (1.0f + 4.0f * t);
}

}  // namespace forcelab::kernels
