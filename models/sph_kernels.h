#pragma once
// The three SPH smoothing kernels of the seed (Mueller et al. 2003), support radius h. Each function takes
// r or r^2 already known to be < h and returns the kernel factor without its constant coefficient; the
// coefficients are separate so a pair loop multiplies them once per particle, not once per pair.
#include <algorithm>
#include <cmath>
#include <numbers>

namespace forcelab::kernels {

// W_poly6(r) = 315 / (64 pi h^9) (h^2 - r^2)^3          (density)
inline double poly6_coefficient(double h) {
  return 315.0 / (64.0 * std::numbers::pi * std::pow(h, 9));
}
inline float poly6_factor(float h2, float r2) {
  const float d = std::max(h2 - r2, 0.0f);
  return d * d * d;
}

// grad W_spiky(r_vec) = -45 / (pi h^6) (h - r)^2 r_vec / r   (pressure)
inline double spiky_gradient_coefficient(double h) {
  return 45.0 / (std::numbers::pi * std::pow(h, 6));
}
inline float spiky_gradient_factor(float h, float r) {
  const float d = std::max(h - r, 0.0f);
  return d * d;
}

// lap W_viscosity(r) = 45 / (pi h^6) (h - r)               (viscosity)
inline double viscosity_laplacian_coefficient(double h) {
  return 45.0 / (std::numbers::pi * std::pow(h, 6));
}
inline float viscosity_laplacian_factor(float h, float r) {
  return std::max(h - r, 0.0f);
}

}  // namespace forcelab::kernels
