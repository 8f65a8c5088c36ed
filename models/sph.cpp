#include "models/sph.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "models/sph_kernels.h"

namespace forcelab {

std::vector<ParamSpec> Sph::parameters() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {
      {"particle_mass", 0.00005, "kg", 0.0, inf, true, "mass M of every particle (Table 6.2)"},
      {"rest_density", 1000.0, "kg/m^3", 0.0, inf, true, "rest density rho_rest (Table 6.2)"},
      {"rest_pressure", 0.0, "Pa", -inf, inf, false, "pressure p_rest at rest density (Table 6.2)"},
      {"gas_stiffness", 1.5, "m^2/s^2", 0.0, inf, false,
       "k_gas in p = p_rest + k_gas (rho - rho_rest); sound speed sqrt(k_gas) (Table 6.2)"},
      {"kernel_length", 0.00641, "m", 0.0, inf, true, "smoothing kernel support h (Table 6.2)"},
      {"viscosity", 0.1, "Pa s", 0.0, inf, false,
       "dynamic viscosity mu (not in Table 6.2; see README for the choice); 0 skips the viscosity term"},
  };
}

Sph::Sph(const ParamValues& v)
    : mass_(float(param(v, "particle_mass"))),
      rest_density_(float(param(v, "rest_density"))),
      rest_pressure_(float(param(v, "rest_pressure"))),
      gas_stiffness_(float(param(v, "gas_stiffness"))),
      h_(float(param(v, "kernel_length"))),
      viscosity_(float(param(v, "viscosity"))) {}

void Sph::attach(ParticleSet& p) {
  density_ = p.add_column("density");
  pressure_ = p.add_column("pressure");
}

void Sph::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile) {
  {
    ScopedTimer t(profile, "sph.density");
    density_pass(p, grid);
  }
  ScopedTimer t(profile, "sph.force");
  // The option picks an instantiation once per evaluation; the pair loop carries no branch on it.
  if (viscosity_ > 0.0f)
    force_pass<true>(p, grid);
  else
    force_pass<false>(p, grid);
}

// Pass 1. Loads 3 floats per candidate pair, 1 compare, 4 flops per neighbour; writes rho_i, p_i once.
void Sph::density_pass(ParticleSet& p, const UniformGrid& grid) const {
  const float h2 = h_ * h_;
  const float scale = float(mass_ * kernels::poly6_coefficient(h_));
  float* rho = p.column(density_).data();
  float* pr = p.column(pressure_).data();
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    float sum = 0.0f;
    grid.for_each_neighbour(p, std::uint32_t(i), h2, [&](std::uint32_t, float, float, float, float r2) {
      sum += kernels::poly6_factor(h2, r2);
    });
    const float d = std::max(1.0f, scale * sum);
    rho[i] = d;
    pr[i] = rest_pressure_ + gas_stiffness_ * (d - rest_density_);
  }
}

// Pass 2. Per neighbour: one sqrt, one division, ~25 flops; loads x, rho, p (and v when viscous).
template <bool kViscous>
void Sph::force_pass(ParticleSet& p, const UniformGrid& grid) const {
  const float h = h_, h2 = h_ * h_;
  const float min_r2 = (1e-6f * h) * (1e-6f * h);
  const float scale =
      float(mass_ * kernels::spiky_gradient_coefficient(h_));  // = M 45/(pi h^6), both kernels
  const float* rho = p.column(density_).data();
  const float* pr = p.column(pressure_).data();
  const float* vx = p.vx.data();
  const float* vy = p.vy.data();
  const float* vz = p.vz.data();
  const float mu = viscosity_;
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const float pi_term = pr[i] / (rho[i] * rho[i]);
    const float vxi = vx[i], vyi = vy[i], vzi = vz[i], rhoi = rho[i];
    float fx = 0, fy = 0, fz = 0;  // pressure sum, along (x_i - x_j)
    float gx = 0, gy = 0, gz = 0;  // viscosity sum
    grid.for_each_neighbour(
        p, std::uint32_t(i), h2, [&](std::uint32_t j, float dx, float dy, float dz, float r2) {
          const float r = std::sqrt(r2);
          if (r2 >= min_r2) {
            const float s = (pi_term + pr[j] / (rho[j] * rho[j])) * kernels::spiky_gradient_factor(h, r) / r;
            fx -= s * dx;  // (dx, dy, dz) = x_j - x_i
            fy -= s * dy;
            fz -= s * dz;
          }
          if constexpr (kViscous) {
            const float w = kernels::viscosity_laplacian_factor(h, r) / (rhoi * rho[j]);
            gx += w * (vx[j] - vxi);
            gy += w * (vy[j] - vyi);
            gz += w * (vz[j] - vzi);
          }
        });
    if constexpr (kViscous) {
      fx += mu * gx;
      fy += mu * gy;
      fz += mu * gz;
    }
    p.ax[i] = scale * fx;
    p.ay[i] = scale * fy;
    p.az[i] = scale * fz;
  }
}

// Three explicit limits (Monaghan 1992; Mueller et al. 2003), the smallest wins:
//   CFL       0.4 h / (c + |v|max),  c = sqrt(dp/drho) = sqrt(k_gas)
//   force     0.25 sqrt(h / |a|max)
//   viscous   0.125 h^2 rho_rest / mu
double Sph::max_stable_dt(const ParticleSet& p) const {
  double v2max = 0.0, a2max = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    v2max =
        std::max(v2max, double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i]);
    a2max =
        std::max(a2max, double(p.ax[i]) * p.ax[i] + double(p.ay[i]) * p.ay[i] + double(p.az[i]) * p.az[i]);
  }
  const double h = h_;
  double dt = 0.4 * h / (std::sqrt(double(gas_stiffness_)) + std::sqrt(v2max));
  if (a2max > 0.0) dt = std::min(dt, 0.25 * std::sqrt(h / std::sqrt(a2max)));
  if (viscosity_ > 0.0f) dt = std::min(dt, 0.125 * h * h * rest_density_ / viscosity_);
  return dt;
}

}  // namespace forcelab
