#include "baseline_sph.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/columns.h"

namespace forcelab::bench {

BaselineSph::BaselineSph(const ParamValues& v, const Vec3f& box_min, const Vec3f& box_max)
    : limits_(sph_entry().make(v)),
      mass_(float(param(v, "particle_mass"))),
      rest_density_(float(param(v, "rest_density"))),
      rest_pressure_(float(param(v, "rest_pressure"))),
      gas_stiffness_(float(param(v, "gas_stiffness"))),
      h_(float(param(v, "kernel_length"))),
      viscosity_(float(param(v, "viscosity"))),
      min_(box_min) {
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    n_[a] = std::max(1, int((box_max[a] - box_min[a]) / h_));
    cells *= std::size_t(n_[a]);
  }
  first_.resize(cells);
  last_.resize(cells);
}

void BaselineSph::attach(ParticleSet& p) {
  density_ = p.add_column("density", true);
  pressure_ = p.add_column("pressure", true);
}

int BaselineSph::cell(float v, int axis) const {
  const int c = int(std::floor((v - min_[axis]) / h_));
  return std::clamp(c, 0, n_[axis] - 1);
}

// Serial counting sort by cell, then F and L.
void BaselineSph::sort(ParticleSet& p) {
  const std::size_t n = p.size(), ncell = first_.size();
  cell_.resize(n);
  order_.resize(n);
  std::vector<std::uint32_t> count(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_[i] = std::uint32_t((cell(p.z[i], 2) * n_[1] + cell(p.y[i], 1)) * n_[0] + cell(p.x[i], 0));
    ++count[cell_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  for (std::size_t c = 0; c < ncell; ++c)
    first_[c] = std::int32_t(count[c]), last_[c] = std::int32_t(count[c + 1]) - 1;
  for (std::size_t i = 0; i < n; ++i) order_[count[cell_[i]]++] = std::uint32_t(i);
  p.reorder(order_);
}

void BaselineSph::compute(ParticleSet& p, const UniformGrid&, Profile& profile, const Finish& finish) {
  {
    ScopedTimer t(profile, "grid");
    sort(p);
  }
  const float h = h_, h2 = h * h;
  const float poly6 = float(315.0 / (64.0 * std::numbers::pi * std::pow(double(h), 9)));
  const float kernel = float(45.0 / (std::numbers::pi * std::pow(double(h), 6)));
  float* rho = p.column(density_).data();
  float* pr = p.column(pressure_).data();
  const auto n = static_cast<std::int64_t>(p.size());
  // Calls f(j) for every particle j of the 27 cells around particle i, cell by cell.
  auto for_27_cells = [&](std::int64_t i, auto&& f) {
    const int cx = cell(p.x[i], 0), cy = cell(p.y[i], 1), cz = cell(p.z[i], 2);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int gx = cx + dx, gy = cy + dy, gz = cz + dz;
          if (gx < 0 || gy < 0 || gz < 0 || gx >= n_[0] || gy >= n_[1] || gz >= n_[2]) continue;
          const std::size_t c = std::size_t((gz * n_[1] + gy) * n_[0] + gx);
          for (std::int32_t j = first_[c]; j <= last_[c]; ++j) f(j);
        }
  };
  {
    ScopedTimer t(profile, "sph.density");
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      float sum = 0.0f;
      for_27_cells(i, [&](std::int32_t j) {
        const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < h2) {
          const float d = h2 - r2;
          sum += d * d * d;
        }
      });
      rho[i] = std::max(1.0f, mass_ * poly6 * sum);
      pr[i] = rest_pressure_ + gas_stiffness_ * (rho[i] - rest_density_);
    }
  }
  {
    ScopedTimer t(profile, "sph.force");
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      float ap[3] = {0, 0, 0}, av[3] = {0, 0, 0};
      for_27_cells(i, [&](std::int32_t j) {
        if (j == i) return;
        const float d[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
        const float r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (r2 >= h2) return;
        const float r = std::sqrt(r2);
        const float dv[3] = {p.vx[j] - p.vx[i], p.vy[j] - p.vy[i], p.vz[j] - p.vz[i]};
        const float pressure = pr[i] / (rho[i] * rho[i]) + pr[j] / (rho[j] * rho[j]);
        for (int k = 0; k < 3; ++k) {
          if (r > 1e-6f * h) ap[k] += pressure * (h - r) * (h - r) * d[k] / r;
          av[k] += viscosity_ * dv[k] / (rho[i] * rho[j]) * (h - r);
        }
      });
      p.ax[i] = mass_ * kernel * (ap[0] + av[0]);
      p.ay[i] = mass_ * kernel * (ap[1] + av[1]);
      p.az[i] = mass_ * kernel * (ap[2] + av[2]);
    }
  }
  finish_in_chunks(p.size(), finish);
}

}  // namespace forcelab::bench
