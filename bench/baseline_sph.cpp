// Compiled once per SIMD target: Highway's foreach_target.h includes this file again for each, with that
// target's compiler flags on every function between HWY_BEFORE_NAMESPACE and HWY_AFTER_NAMESPACE.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "baseline_sph.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "baseline_sph.h"
#include "core/columns.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::bench::HWY_NAMESPACE {

using State = BaselineSph::State;

int Cell(const State& s, float v, int axis) {
  const int c = int(std::floor((v - s.min[axis]) / s.h));
  return std::clamp(c, 0, s.n[axis] - 1);
}

// The cells around particle i that lie in the grid, up to 27, as their first[] and last[] entries.
struct Range {
  std::int32_t first, last;
};
int NeighbourCells(const State& s, const ParticleSet& p, std::int64_t i, Range* out) {
  const int cx = Cell(s, p.x[i], 0), cy = Cell(s, p.y[i], 1), cz = Cell(s, p.z[i], 2);
  int count = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int gx = cx + dx, gy = cy + dy, gz = cz + dz;
        if (gx < 0 || gy < 0 || gz < 0 || gx >= s.n[0] || gy >= s.n[1] || gz >= s.n[2]) continue;
        const std::size_t c = std::size_t((gz * s.n[1] + gy) * s.n[0] + gx);
        out[count++] = {s.first[c], s.last[c]};
      }
  return count;
}

// Serial counting sort by cell: F, L and the order that sorts the particles.
void Sort(State& s, const ParticleSet& p) {
  const std::size_t n = p.size(), ncell = s.first.size();
  s.cell.resize(n);
  s.order.resize(n);
  std::vector<std::uint32_t> count(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    s.cell[i] =
        std::uint32_t((Cell(s, p.z[i], 2) * s.n[1] + Cell(s, p.y[i], 1)) * s.n[0] + Cell(s, p.x[i], 0));
    ++count[s.cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  for (std::size_t c = 0; c < ncell; ++c)
    s.first[c] = std::int32_t(count[c]), s.last[c] = std::int32_t(count[c + 1]) - 1;
  for (std::size_t i = 0; i < n; ++i) s.order[count[s.cell[i]]++] = std::uint32_t(i);
}

void Density(const State& s, ParticleSet& p) {
  const float h2 = s.h * s.h;
  const float poly6 = float(315.0 / (64.0 * std::numbers::pi * std::pow(double(s.h), 9)));
  float* rho = p.column(s.density).data();
  float* pr = p.column(s.pressure).data();
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    Range cells[27];
    const int ncells = NeighbourCells(s, p, i, cells);
    float sum = 0.0f;
    for (int c = 0; c < ncells; ++c)
      for (std::int32_t j = cells[c].first; j <= cells[c].last; ++j) {
        const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < h2) {
          const float d = h2 - r2;
          sum += d * d * d;
        }
      }
    rho[i] = std::max(1.0f, s.mass * poly6 * sum);
    pr[i] = s.rest_pressure + s.gas_stiffness * (rho[i] - s.rest_density);
  }
}

void Force(const State& s, ParticleSet& p) {
  const float h = s.h, h2 = h * h;
  const float kernel = float(45.0 / (std::numbers::pi * std::pow(double(h), 6)));
  const float* rho = p.column(s.density).data();
  const float* pr = p.column(s.pressure).data();
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    Range cells[27];
    const int ncells = NeighbourCells(s, p, i, cells);
    float ap[3] = {0, 0, 0}, av[3] = {0, 0, 0};
    for (int c = 0; c < ncells; ++c)
      for (std::int32_t j = cells[c].first; j <= cells[c].last; ++j) {
        if (j == i) continue;
        const float d[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
        const float r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (r2 >= h2) continue;
        const float r = std::sqrt(r2);
        const float dv[3] = {p.vx[j] - p.vx[i], p.vy[j] - p.vy[i], p.vz[j] - p.vz[i]};
        const float pressure = pr[i] / (rho[i] * rho[i]) + pr[j] / (rho[j] * rho[j]);
        for (int k = 0; k < 3; ++k) {
          if (r > 1e-6f * h) ap[k] += pressure * (h - r) * (h - r) * d[k] / r;
          av[k] += s.viscosity * dv[k] / (rho[i] * rho[j]) * (h - r);
        }
      }
    p.ax[i] = s.mass * kernel * (ap[0] + av[0]);
    p.ay[i] = s.mass * kernel * (ap[1] + av[1]);
    p.az[i] = s.mass * kernel * (ap[2] + av[2]);
  }
}

}  // namespace forcelab::bench::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab::bench {

HWY_EXPORT(Sort);
HWY_EXPORT(Density);
HWY_EXPORT(Force);

BaselineSph::BaselineSph(const ParamValues& v, const Vec3f& box_min, const Vec3f& box_max, Portable portable)
    : limits_(sph_entry().make(v)), portable_(portable) {
  s_.mass = float(param(v, "particle_mass"));
  s_.rest_density = float(param(v, "rest_density"));
  s_.rest_pressure = float(param(v, "rest_pressure"));
  s_.gas_stiffness = float(param(v, "gas_stiffness"));
  s_.h = float(param(v, "kernel_length"));
  s_.viscosity = float(param(v, "viscosity"));
  s_.min = box_min;
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    s_.n[a] = std::max(1, int((box_max[a] - box_min[a]) / s_.h));
    cells *= std::size_t(s_.n[a]);
  }
  s_.first.resize(cells);
  s_.last.resize(cells);
}

void BaselineSph::attach(ParticleSet& p) {
  s_.density = p.add_column("density", true);
  s_.pressure = p.add_column("pressure", true);
}

void BaselineSph::compute(ParticleSet& p, const UniformGrid&, Profile& profile, const Finish& finish) {
  const bool own = portable_ == Portable::kNo;
  {
    ScopedTimer t(profile, "grid");
    (own ? HWY_DYNAMIC_DISPATCH(Sort) : HWY_STATIC_DISPATCH(Sort))(s_, p);
    p.reorder(s_.order);
  }
  {
    ScopedTimer t(profile, "sph.density");
    (own ? HWY_DYNAMIC_DISPATCH(Density) : HWY_STATIC_DISPATCH(Density))(s_, p);
  }
  {
    ScopedTimer t(profile, "sph.force");
    (own ? HWY_DYNAMIC_DISPATCH(Force) : HWY_STATIC_DISPATCH(Force))(s_, p);
  }
  finish_in_chunks(p.size(), finish);
}

}  // namespace forcelab::bench
#endif  // HWY_ONCE
