// The SPH kernels: normalisation and symmetry.
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "models/sph_kernels.h"

using namespace forcelab;

TEST_CASE("poly6 integrates to one over its support", "[kernels]") {
  const double h = 0.00641;
  // Radial integral of 4 pi r^2 W(r) by composite Simpson on 2000 intervals: the integrand is a polynomial of
  // degree 8, so the quadrature error is ~1e-12, far below the tolerance.
  const int n = 2000;
  const double c = kernels::poly6_coefficient(h);
  auto f = [&](double r) { return 4.0 * std::numbers::pi * r * r * c * std::pow(h * h - r * r, 3); };
  double sum = f(0.0) + f(h);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(h * i / n);
  CHECK(sum * (h / n) / 3.0 == Approx(1.0).epsilon(1e-9));

  // The float factor the density pass sums, on a fine lattice: a Riemann sum, error O((a/h)^2) ~ 1e-3 here.
  const double a = h / 40.0;
  double lattice = 0.0;
  const float h2 = float(h * h);
  for (int i = -40; i <= 40; ++i)
    for (int j = -40; j <= 40; ++j)
      for (int k = -40; k <= 40; ++k) {
        const float r2 = float((i * i + j * j + k * k) * a * a);
        if (r2 < h2) lattice += std::pow(h2 - r2, 3.0f);  // the density pass's factor
      }
  CHECK(lattice * c * a * a * a == Approx(1.0).epsilon(2e-3));
}

namespace {
const double kH = 0.00641;
// The kernels themselves (Mueller et al. 2003), whose derivatives the model's factors must be.
double w_spiky(double x, double y, double z) {
  const double r = std::sqrt(x * x + y * y + z * z);
  return r < kH ? 15.0 / (std::numbers::pi * std::pow(kH, 6)) * std::pow(kH - r, 3) : 0.0;
}
double w_viscosity(double x, double y, double z) {
  const double r = std::sqrt(x * x + y * y + z * z), h = kH;
  return 15.0 / (2.0 * std::numbers::pi * h * h * h) *
         (-r * r * r / (2.0 * h * h * h) + r * r / (h * h) + h / (2.0 * r) - 1.0);
}
const double kOffsets[][3] = {{0.001, 0.002, -0.0005}, {-0.003, 0.0, 0.004}, {0.0015, -0.0022, 0.0031}};
}  // namespace

TEST_CASE("the spiky gradient is minus the kernel's derivative and antisymmetric", "[kernels]") {
  const double c = kernels::spiky_gradient_coefficient(kH), e = 1e-8;
  for (const auto& d : kOffsets) {
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    REQUIRE(r < kH);
    const double factor = c * std::pow(float(kH) - float(r), 2.0f);  // the force pass's factor
    for (int k = 0; k < 3; ++k) {
      double p[3] = {d[0], d[1], d[2]}, m[3] = {d[0], d[1], d[2]};
      p[k] += e, m[k] -= e;
      const double grad = (w_spiky(p[0], p[1], p[2]) - w_spiky(m[0], m[1], m[2])) / (2 * e);
      // The pair loop's term: +factor * (x_i - x_j)/r = -grad W. The factor is float (1e-7 relative) and the
      // central difference carries ~1e-6 of the gradient's magnitude in round-off: 1e-5 of the magnitude.
      const double tolerance = 1e-5 * factor;
      CHECK(std::abs(factor * d[k] / r + grad) < tolerance);
      // grad W(x_j - x_i) = -grad W(x_i - x_j)
      const double grad_ji = (w_spiky(-m[0], -m[1], -m[2]) - w_spiky(-p[0], -p[1], -p[2])) / (2 * e);
      CHECK(std::abs(grad_ji + grad) < tolerance);
    }
  }
}

TEST_CASE("the viscosity factor is the viscosity kernel's Laplacian", "[kernels]") {
  const double c = kernels::viscosity_laplacian_coefficient(kH), e = 1e-5;
  for (const auto& d : kOffsets) {
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double lap = 0.0;  // central second differences: truncation O(e^2) relative to r^2, ~1e-5 here
    for (int k = 0; k < 3; ++k) {
      double p[3] = {d[0], d[1], d[2]}, m[3] = {d[0], d[1], d[2]};
      p[k] += e, m[k] -= e;
      lap += (w_viscosity(p[0], p[1], p[2]) - 2 * w_viscosity(d[0], d[1], d[2]) +
              w_viscosity(m[0], m[1], m[2])) /
             (e * e);
    }
    CHECK(c * (float(kH) - float(r)) == Approx(lap).epsilon(1e-3));  // the force pass's viscosity factor
  }
}
