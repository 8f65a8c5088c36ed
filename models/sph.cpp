#include "models/sph.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

#include "grid/neighbour_tile.h"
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

// Pass 1. Per candidate: 9 flops on x, y, z from the cell's tile, no branch (outside the kernel the factor
// is 0), so the loop vectorises. Writes rho_i, p_i, and for pass 2 p_i/rho_i^2 and 1/rho_i.
void Sph::density_pass(ParticleSet& p, const UniformGrid& grid) {
  const float h2 = h_ * h_;
  const float scale = float(mass_ * kernels::poly6_coefficient(h_));
  const std::size_t n = p.size();
  pressure_term_.resize(n);
  inv_density_.resize(n);
  tiles_.resize(std::size_t(omp_get_max_threads()));
  float* rho = p.column(density_).data();
  float* pr = p.column(pressure_).data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  grid.for_each_cell([&, h2](int t, std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
    NeighbourTile& tile = tiles_[std::size_t(t)];
    tile.gather(grid, c, {px, py, pz});
    const float *tx = tile.column(0), *ty = tile.column(1), *tz = tile.column(2);
    const std::size_t m = tile.size();
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = px[i], yi = py[i], zi = pz[i];
      float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
      for (std::size_t j = 0; j < m; ++j) {
        const float dx = tx[j] - xi, dy = ty[j] - yi, dz = tz[j] - zi;
        sum += kernels::poly6_factor(h2, dx * dx + dy * dy + dz * dz);
      }
      const float d = std::max(1.0f, scale * sum);
      const float pi = rest_pressure_ + gas_stiffness_ * (d - rest_density_);
      rho[i] = d;
      pr[i] = pi;
      pressure_term_[i] = pi / (d * d);
      inv_density_[i] = 1.0f / d;
    }
  });
}

// Pass 2. Per candidate: x, y, z, p/rho^2 (and 1/rho, v when viscous) from the cell's tile; one sqrt, one
// division, ~25 flops, no branch: r is floored at 1e-6 h (the pressure term of a closer pair is masked off)
// and the kernel factors are 0 outside the kernel, so the loop vectorises.
template <bool kViscous>
void Sph::force_pass(ParticleSet& p, const UniformGrid& grid) {
  const float h = h_, min_r2 = (1e-6f * h) * (1e-6f * h);
  const float scale = float(mass_ * kernels::spiky_gradient_coefficient(h_));  // = M 45/(pi h^6), both kernels
  const float* pt = pressure_term_.data();
  const float* inv_rho = inv_density_.data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  const float mu = viscosity_;
  // The pair loops read only locals of the lambda: a scalar reached through the closure could alias the
  // reduction's private copies, and the loop would not vectorise.
  grid.for_each_cell([&, h, min_r2, mu](int t, std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
    NeighbourTile& tile = tiles_[std::size_t(t)];
    if constexpr (kViscous)
      tile.gather(grid, c, {px, py, pz, pt, inv_rho, vx, vy, vz});
    else
      tile.gather(grid, c, {px, py, pz, pt});
    const float *tx = tile.column(0), *ty = tile.column(1), *tz = tile.column(2), *tp = tile.column(3);
    const float *tr = kViscous ? tile.column(4) : nullptr, *tvx = kViscous ? tile.column(5) : nullptr,
                *tvy = kViscous ? tile.column(6) : nullptr, *tvz = kViscous ? tile.column(7) : nullptr;
    const std::size_t m = tile.size();
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = px[i], yi = py[i], zi = pz[i], pti = pt[i];
      const float vxi = vx[i], vyi = vy[i], vzi = vz[i];
      const float mi = kViscous ? mu * inv_rho[i] : 0.0f;  // mu / rho_i
      // Pressure and viscosity in one sum: three accumulators, so three horizontal reductions per particle.
      float fx = 0, fy = 0, fz = 0;
#pragma omp simd reduction(+ : fx, fy, fz)
      for (std::size_t j = 0; j < m; ++j) {
        const float dx = tx[j] - xi, dy = ty[j] - yi, dz = tz[j] - zi;  // x_j - x_i
        const float r2 = dx * dx + dy * dy + dz * dz;
        const float r = std::sqrt(std::max(r2, min_r2));
        const float near = r2 >= min_r2 ? 1.0f : 0.0f;  // masks the pressure term of a coincident pair
        const float s = near * (pti + tp[j]) * kernels::spiky_gradient_factor(h, r) / r;
        fx -= s * dx;  // along x_i - x_j
        fy -= s * dy;
        fz -= s * dz;
        if constexpr (kViscous) {
          const float w = mi * kernels::viscosity_laplacian_factor(h, r) * tr[j];  // mu (h - r) / (rho_i rho_j)
          fx += w * (tvx[j] - vxi);
          fy += w * (tvy[j] - vyi);
          fz += w * (tvz[j] - vzi);
        }
      }
      p.ax[i] = scale * fx;
      p.ay[i] = scale * fy;
      p.az[i] = scale * fz;
    }
  });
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
