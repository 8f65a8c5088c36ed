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

namespace {

// One block of 16 candidates for K = 1 or 2 particles of one cell: the poly6 factors, summed lane by lane
// into acc[particle][lane]. A free function for the same reason as force_block below.
template <int K>
inline void density_block(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                          std::uint32_t lanes, const float* a, const float* b, float h2,
                          float* __restrict acc) {
  constexpr std::uint32_t L = UniformGrid::kLanes;
#pragma omp simd
  for (std::uint32_t l = 0; l < L; ++l) {
    const float in = l < lanes ? 1.0f : 0.0f;  // lanes past the range hold finite values
    const float dx = X[l] - a[0], dy = Y[l] - a[1], dz = Z[l] - a[2];
    acc[l] += in * kernels::poly6_factor(h2, dx * dx + dy * dy + dz * dz);
    if constexpr (K == 2) {
      const float ex = X[l] - b[0], ey = Y[l] - b[1], ez = Z[l] - b[2];
      acc[L + l] += in * kernels::poly6_factor(h2, ex * ex + ey * ey + ez * ez);
    }
  }
}

}  // namespace

// Pass 1, two particles of a cell at a time. Per candidate and particle: 9 flops on x, y, z, no branch
// (outside the kernel the factor is 0): each block of 16 candidates is one vector iteration. Writes rho_i,
// p_i, and for pass 2 p_i/rho_i^2 and 1/rho_i.
void Sph::density_pass(ParticleSet& p, const UniformGrid& grid) {
  constexpr std::uint32_t L = UniformGrid::kLanes;
  const float h2 = h_ * h_;
  const float scale = float(mass_ * kernels::poly6_coefficient(h_));
  const std::size_t n = p.size();
  pressure_term_.resize(n + ParticleSet::kSlack);
  inv_density_.resize(n + ParticleSet::kSlack);
  float* rho = p.column(density_).data();
  float* pr = p.column(pressure_).data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  auto finish = [&](std::uint32_t i, const float* acc) {
    float sum = 0.0f;
    for (std::uint32_t l = 0; l < L; ++l) sum += acc[l];
    const float d = std::max(1.0f, scale * sum);
    const float pi = rest_pressure_ + gas_stiffness_ * (d - rest_density_);
    rho[i] = d;
    pr[i] = pi;
    pressure_term_[i] = pi / (d * d);
    inv_density_[i] = 1.0f / d;
  };
  grid.for_each_cell([&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; i += 2) {
      const bool pair = i + 1 < end;
      const float a[3] = {px[i], py[i], pz[i]};
      const float b[3] = {px[pair ? i + 1 : i], py[pair ? i + 1 : i], pz[pair ? i + 1 : i]};
      float acc[2 * L] = {};
      grid.for_each_cell_range(c, [&](std::uint32_t rb, std::uint32_t re) {
        for (std::uint32_t j = rb; j < re; j += L) {
          if (pair)
            density_block<2>(px + j, py + j, pz + j, re - j, a, b, h2, acc);
          else
            density_block<1>(px + j, py + j, pz + j, re - j, a, b, h2, acc);
        }
      });
      finish(i, acc);
      if (pair) finish(i + 1, acc + L);
    }
  });
}

namespace {

// What pass 2 needs of particle i.
struct Home {
  float x, y, z, pt, vx, vy, vz, mi;  // position, p/rho^2, velocity, mu/rho (0 without viscosity)
};

// One block of 16 candidates (the column pointers start at the block) for K = 1 or 2 particles of one
// cell, which share the block's loads. Sums the pressure and viscosity terms lane by lane into acc:
// [particle][component][lane]. A free function with restrict pointers and by-value particles, so that
// nothing the loop reads can alias acc and GCC vectorises it.
template <int K, bool kViscous>
inline void force_block(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                        const float* __restrict P, const float* __restrict R, const float* __restrict VX,
                        const float* __restrict VY, const float* __restrict VZ, std::uint32_t lanes,
                        const Home a, const Home b, float h, float min_r2, float* __restrict acc) {
  constexpr std::uint32_t L = UniformGrid::kLanes;
#pragma omp simd
  for (std::uint32_t l = 0; l < L; ++l) {
    const float in = l < lanes ? 1.0f : 0.0f;  // lanes past the range hold finite values: in * f = 0
    auto term = [&](const Home& i, float* __restrict out) {
      const float dx = X[l] - i.x, dy = Y[l] - i.y, dz = Z[l] - i.z;  // x_j - x_i
      const float r2 = dx * dx + dy * dy + dz * dz;
      const float r = std::sqrt(std::max(r2, min_r2));
      const float near = r2 >= min_r2 ? 1.0f : 0.0f;  // masks the pressure term of a coincident pair
      const float s = near * (i.pt + P[l]) * kernels::spiky_gradient_factor(h, r) / r;
      float fx = -s * dx, fy = -s * dy, fz = -s * dz;  // along x_i - x_j
      if constexpr (kViscous) {
        const float w = i.mi * kernels::viscosity_laplacian_factor(h, r) * R[l];  // mu (h - r)/(rho_i rho_j)
        fx += w * (VX[l] - i.vx), fy += w * (VY[l] - i.vy), fz += w * (VZ[l] - i.vz);
      }
      out[l] += in * fx;
      out[L + l] += in * fy;
      out[2 * L + l] += in * fz;
    };
    term(a, acc);
    if constexpr (K == 2) term(b, acc + 3 * L);
  }
}

}  // namespace

// Pass 2, two particles of a cell at a time (they share the cell's ranges and each block's loads). Per
// candidate and particle: one sqrt, one division, ~30 flops, no branch: r is floored at 1e-6 h and the
// kernel factors are 0 outside the kernel, so each block of 16 candidates is one vector iteration.
template <bool kViscous>
void Sph::force_pass(ParticleSet& p, const UniformGrid& grid) const {
  constexpr std::uint32_t L = UniformGrid::kLanes;
  const float h = h_, min_r2 = (1e-6f * h) * (1e-6f * h);
  const float scale =
      float(mass_ * kernels::spiky_gradient_coefficient(h_));  // = M 45/(pi h^6), both kernels
  const float* pt = pressure_term_.data();
  const float* inv_rho = inv_density_.data();
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  auto home = [&](std::uint32_t i) {
    return Home{px[i], py[i], pz[i], pt[i], vx[i], vy[i], vz[i], kViscous ? viscosity_ * inv_rho[i] : 0.0f};
  };
  auto finish = [&](std::uint32_t i, const float* acc) {
    float f[3] = {0.0f, 0.0f, 0.0f};
    for (int d = 0; d < 3; ++d)
      for (std::uint32_t l = 0; l < L; ++l) f[d] += acc[d * L + l];
    p.ax[i] = scale * f[0];
    p.ay[i] = scale * f[1];
    p.az[i] = scale * f[2];
  };
  grid.for_each_cell([&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; i += 2) {
      const bool pair = i + 1 < end;
      const Home a = home(i), b = pair ? home(i + 1) : a;
      float acc[6 * L] = {};
      grid.for_each_cell_range(c, [&](std::uint32_t rb, std::uint32_t re) {
        for (std::uint32_t j = rb; j < re; j += L) {
          if (pair)
            force_block<2, kViscous>(px + j, py + j, pz + j, pt + j, inv_rho + j, vx + j, vy + j, vz + j,
                                     re - j, a, b, h, min_r2, acc);
          else
            force_block<1, kViscous>(px + j, py + j, pz + j, pt + j, inv_rho + j, vx + j, vy + j, vz + j,
                                     re - j, a, b, h, min_r2, acc);
        }
      });
      finish(i, acc);
      if (pair) finish(i + 1, acc + 3 * L);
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
