#include "models/spring_mass.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/columns.h"

namespace forcelab {

std::vector<ParamSpec> SpringMass::parameters() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {
      {"particle_mass", 0.00005, "kg", 0.0, inf, true,
       "mass M of every particle (the SPH water's, Table 6.2)"},
      {"particle_radius", 0.00182675, "m", 0.0, inf, true,
       "contact radius; particles touch at d0 = 2 * radius (default: half the seed water's spacing)"},
      {"stiffness", 50.0, "N/m", 0.0, inf, false, "spring constant k of the contact"},
      {"damping", 0.01, "kg/s", 0.0, inf, false, "dashpot c on the relative velocity"},
      {"shear", 0.005, "kg/s", 0.0, inf, false, "friction s on the tangential relative velocity; 0 skips it"},
      {"attraction", 0.0, "N/m", 0.0, inf, false,
       "cohesion alpha pulling touching particles together; 0 skips it"},
  };
}

SpringMass::SpringMass(const ParamValues& v)
    : mass_(float(param(v, "particle_mass"))),
      radius_(float(param(v, "particle_radius"))),
      stiffness_(float(param(v, "stiffness"))),
      damping_(float(param(v, "damping"))),
      shear_(float(param(v, "shear"))),
      attraction_(float(param(v, "attraction"))) {}

void SpringMass::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile) {
  ScopedTimer t(profile, "spring_mass.contact");
  // Disabled terms are separate instantiations, chosen once per evaluation.
  const bool shear = shear_ > 0.0f, attraction = attraction_ > 0.0f;
  if (shear && attraction)
    contact_pass<true, true>(p, grid);
  else if (shear)
    contact_pass<true, false>(p, grid);
  else if (attraction)
    contact_pass<false, true>(p, grid);
  else
    contact_pass<false, false>(p, grid);
}

// Meets every pair once, from the earlier of its two cells (UniformGrid::for_each_forward_range), and adds
// its force to both particles, in layers so that no two threads write the same particle (see
// UniformGrid::for_each_cell_in_layers). Per candidate: loads x, y, z of j and one compare; per contact one
// sqrt, one division, ~30 flops, the velocity of j and its acceleration updated. At cell = d0 a cell holds
// about one particle, so the ranges are ~3 candidates long: too short for a vector loop to pay; the scalar
// loop with a branch is faster here (bench/). The constants are taken per unit mass, so the sums are the
// accelerations.
template <bool kShear, bool kAttraction>
void SpringMass::contact_pass(ParticleSet& p, const UniformGrid& grid) const {
  const float d0 = 2.0f * radius_, d02 = d0 * d0;
  const float min_r2 = (1e-6f * d0) * (1e-6f * d0);
  const float inv_m = 1.0f / mass_;
  const float k = stiffness_ * inv_m, c = damping_ * inv_m, s = shear_ * inv_m, alpha = attraction_ * inv_m;
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  float *ax = p.ax.data(), *ay = p.ay.data(), *az = p.az.data();
  zero_columns(p.size(), ax, ay, az);
  grid.for_each_cell_in_layers([&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = px[i], yi = py[i], zi = pz[i], vxi = vx[i], vyi = vy[i], vzi = vz[i];
      float fx = 0, fy = 0, fz = 0;  // on i; j receives minus each pair's share
      grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
        for (std::uint32_t j = jb; j < je; ++j) {
          const float dx = px[j] - xi, dy = py[j] - yi, dz = pz[j] - zi;
          const float r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= d02 || r2 < min_r2) continue;  // apart, or coincident
          const float d = std::sqrt(r2);
          const float inv_d = 1.0f / d;
          const float nx = dx * inv_d, ny = dy * inv_d, nz = dz * inv_d;
          const float rvx = vx[j] - vxi, rvy = vy[j] - vyi, rvz = vz[j] - vzi;
          const float spring = -k * (d0 - d);
          float gx = spring * nx + c * rvx, gy = spring * ny + c * rvy, gz = spring * nz + c * rvz;
          if constexpr (kShear) {
            const float vn = rvx * nx + rvy * ny + rvz * nz;
            gx += s * (rvx - vn * nx), gy += s * (rvy - vn * ny), gz += s * (rvz - vn * nz);
          }
          if constexpr (kAttraction) gx += alpha * dx, gy += alpha * dy, gz += alpha * dz;
          fx += gx, fy += gy, fz += gz;
          ax[j] -= gx, ay[j] -= gy, az[j] -= gz;
        }
      });
      ax[i] += fx, ay[i] += fy, az[i] += fz;
    }
  });
}

std::optional<double> SpringMass::potential_energy(const ParticleSet& p, const UniformGrid& grid) const {
  const double d0 = 2.0 * double(radius_), d02 = d0 * d0, k = stiffness_, alpha = attraction_;
  const float d02f = float(d02);
  // Each pair's energy goes to the earlier particle; the per-particle sums are then added in memory order,
  // so the total is the same for any thread count.
  std::vector<double> e(p.size(), 0.0);
  grid.for_each_cell_in_layers([&](std::uint32_t cell, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
      double sum = 0.0;
      grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
        for (std::uint32_t j = jb; j < je; ++j) {
          const float dx = p.x[j] - xi, dy = p.y[j] - yi, dz = p.z[j] - zi;
          const float r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= d02f) continue;
          const double d = std::sqrt(double(r2));
          sum += 0.5 * k * (d0 - d) * (d0 - d) + 0.5 * alpha * (double(r2) - d02);
        }
      });
      e[i] = sum;
    }
  });
  double total = 0.0;
  for (double v : e) total += v;
  return total;
}

// Three limits, the smallest wins:
//   springs   the largest eigenvalue of a particle's contact stiffness is at most 4k + 12 alpha in close
//             packing (12 contacts; the central springs sum n n^T to 4 I, cohesion alpha (x_j - x_i) adds
//             alpha I per contact), so omega_max^2 <= 2 (4k + 12 alpha) / M over the pair's relative motion,
//             and explicit schemes need dt < 2 / omega_max;
//   dashpots  c + s on at most the same 4 directions: dt < M / (4 (c + s));
//   speed     no particle moves more than a fifth of a contact diameter per step, 0.2 d0 / |v|max, so
//             contacts are met and resolved rather than passed through.
double SpringMass::stable_dt(const StateBounds& b) const {
  double dt = std::numeric_limits<double>::infinity();
  const double stiffness = 4.0 * double(stiffness_) + 12.0 * double(attraction_);
  if (stiffness > 0.0) dt = 2.0 / std::sqrt(2.0 * stiffness / mass_);
  if (damping_ + shear_ > 0.0f) dt = std::min(dt, double(mass_) / (4.0 * (damping_ + shear_)));
  if (b.max_speed > 0.0) dt = std::min(dt, 0.2 * 2.0 * double(radius_) / b.max_speed);
  return dt;
}

}  // namespace forcelab
