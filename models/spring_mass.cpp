#include "models/spring_mass.h"

#include <algorithm>
#include <chrono>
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

void SpringMass::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) {
  const auto start = std::chrono::steady_clock::now();
  // Where the candidates come from (see contact_pass): the list while it holds; else the grid's ranges,
  // listed on the way unless the last list was never read and the grid is fresh (in a flow that rebuilds
  // the grid at most steps a list seldom lasts to the next one, and listing is not free: it writes every
  // candidate within d0 + margin). The profile times the passes over the list (spring_mass.contact) apart
  // from those over the ranges (spring_mass.ranges).
  const bool kept = grid.generation() == evaluated_generation_;
  evaluated_generation_ = grid.generation();
  Candidates from = Candidates::kRanges;
  if (list_holds(p, grid))
    from = Candidates::kList, ++list_reads_;
  else if (kept || list_reads_ != 0)
    from = Candidates::kRangesListed, list_reads_ = 0;
  // Disabled terms and the candidates' source are separate instantiations, chosen once per evaluation.
  auto pass = [&]<bool kShear, bool kAttraction>() {
    if (from == Candidates::kList)
      contact_pass<kShear, kAttraction, Candidates::kList>(p, grid, finish);
    else if (from == Candidates::kRangesListed)
      contact_pass<kShear, kAttraction, Candidates::kRangesListed>(p, grid, finish);
    else
      contact_pass<kShear, kAttraction, Candidates::kRanges>(p, grid, finish);
  };
  const bool shear = shear_ > 0.0f, attraction = attraction_ > 0.0f;
  if (shear && attraction)
    pass.template operator()<true, true>();
  else if (shear)
    pass.template operator()<true, false>();
  else if (attraction)
    pass.template operator()<false, true>();
  else
    pass.template operator()<false, false>();
  if (from == Candidates::kRangesListed) {
    listed_generation_ = grid.generation();
    // A list made where the grid was built, on cells with a skin of at most the margin, holds for as long
    // as the cells do (list_holds), so it needs no positions of its own.
    listed_at_build_ = grid.just_built() && grid.skin() > 0.0f && grid.skin() <= kListMargin * 2.0f * radius_;
    if (listed_at_build_) {
      listed_x_.clear(), listed_y_.clear(), listed_z_.clear();
    } else {
      listed_x_.assign(p.x.begin(), p.x.begin() + std::ptrdiff_t(p.size()));
      listed_y_.assign(p.y.begin(), p.y.begin() + std::ptrdiff_t(p.size()));
      listed_z_.assign(p.z.begin(), p.z.begin() + std::ptrdiff_t(p.size()));
    }
  }
  profile.add(from == Candidates::kList ? "spring_mass.contact" : "spring_mass.ranges",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

// The list made at the last listing pass still holds every pair that can be in contact now if the grid
// has not been rebuilt since (the same generation: the cells still hold, so a pair in cells that are not
// adjacent is not in contact) and no particle has moved margin/2 since: a pair of adjacent cells left out
// was at least d0 + margin apart then, so it is still at least d0 apart. For a list made at the grid's
// build, on cells with a skin s <= margin, the grid's own test is that one: it keeps the cells only while
// no particle has moved more than s/2 <= margin/2 since the build, so the same generation is enough.
bool SpringMass::list_holds(const ParticleSet& p, const UniformGrid& grid) const {
  if (grid.generation() != listed_generation_) return false;
  if (listed_at_build_) return true;
  if (listed_x_.size() != p.size()) return false;
  const float half = 0.5f * kListMargin * 2.0f * radius_, limit2 = half * half;
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const float *x0 = listed_x_.data(), *y0 = listed_y_.data(), *z0 = listed_z_.data();
  const auto n = std::int64_t(p.size());
  float moved2 = 0.0f;
#pragma omp parallel for simd schedule(static) reduction(max : moved2)
  for (std::int64_t i = 0; i < n; ++i) {
    const float dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
  }
  return moved2 < limit2;
}

// Meets every pair once, from the earlier of its two cells (UniformGrid::for_each_forward_range), and adds
// its force to both particles. The visit of a layer of cells adds the pairs within the layer to ax, ay, az
// and those with the next layer to that layer's own sums below_x_, below_y_, below_z_, which the layer's
// `last` adds in; so no two visits write the same value and the layers go to the threads in any order
// (UniformGrid::for_each_layer_apart), every particle's sums added in the same order for any number of
// threads. Per candidate: loads x, y, z of j and one compare; per contact one sqrt, one division, ~30 flops,
// the velocity of j and its acceleration updated. The constants are taken per unit mass, so the sums are the
// accelerations.
//
// At cell = 1.1 d0 (the default skin) a cell holds about 1.3 particles and its forward ranges about 18
// candidates, few of them in contact (2.9 on the seed scene at rest): walking the ranges costs more than the
// contacts. So a pass over the ranges may also list (kRangesListed), per layer of cells, each particle's
// candidates within d0 + margin in the order met; while the list holds (list_holds), the pass reads the
// candidates from it instead (kList), walking the particles a layer at a time without a visit per cell
// (which at a particle per cell cost a fifth of the pass). The candidates it leaves out cannot be in
// contact, so every pass adds the same terms in the same order.
template <bool kShear, bool kAttraction, SpringMass::Candidates kFrom>
void SpringMass::contact_pass(ParticleSet& p, const UniformGrid& grid, const Finish& finish) {
  const float d0 = 2.0f * radius_, d02 = d0 * d0;
  const float listed2 = (1.0f + kListMargin) * d0 * (1.0f + kListMargin) * d0;
  const float min_r2 = (1e-6f * d0) * (1e-6f * d0);
  const float inv_m = 1.0f / mass_;
  const float k = stiffness_ * inv_m, c = damping_ * inv_m, s = shear_ * inv_m, alpha = attraction_ * inv_m;
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const float *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  float *ax = p.ax.data(), *ay = p.ay.data(), *az = p.az.data();
  below_x_.resize(p.size()), below_y_.resize(p.size()), below_z_.resize(p.size());
  float *bx = below_x_.data(), *by = below_y_.data(), *bz = below_z_.data();
  // A visit clears what it is about to write: its layer's sums, and the next layer's sums from below (and
  // layer 0's, which nothing writes, so that every `last` adds the same way).
  auto clear = [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_end) {
    zero_range(begin, end, ax, ay, az);
    zero_range(z == 0 ? begin : end, next_end, bx, by, bz);
  };
  auto last = [&](std::uint32_t begin, std::uint32_t end) {
    const std::size_t m = end - begin;
    segment(ax, begin, m) += segment(bx, begin, m), segment(ay, begin, m) += segment(by, begin, m);
    segment(az, begin, m) += segment(bz, begin, m);
    finish(begin, end);
  };
  // One list per layer of cells, each read or written front to back by the one thread that visits the
  // layer: per particle, its count of candidates and then their indices.
  constexpr bool kListing = kFrom == Candidates::kRangesListed;
  if constexpr (kListing) {
    layers_.resize(std::size_t(grid.dims()[2]));
    for (auto& list : layers_) list.clear();
  }
  // The contacts of particle i with the candidates that `candidates` calls the given function on, each
  // with the sums that receive j's share: ax, ay, az for a j of i's layer, below_* for one of the next.
  auto home = [&](std::uint32_t i, auto&& candidates) {
    const float xi = px[i], yi = py[i], zi = pz[i], vxi = vx[i], vyi = vy[i], vzi = vz[i];
    float fx = 0, fy = 0, fz = 0;  // on i; j receives minus each pair's share
    candidates([&](std::uint32_t j, std::vector<std::uint32_t>* list, float* tx, float* ty, float* tz) {
      const float dx = px[j] - xi, dy = py[j] - yi, dz = pz[j] - zi;
      const float r2 = dx * dx + dy * dy + dz * dz;
      if constexpr (kListing)
        if (r2 < listed2) list->push_back(j);
      if (r2 >= d02 || r2 < min_r2) return;  // apart, or coincident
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
      tx[j] -= gx, ty[j] -= gy, tz[j] -= gz;
    });
    ax[i] += fx, ay[i] += fy, az[i] += fz;
  };
  if constexpr (kFrom == Candidates::kList) {
    // The list holds the particles in the order the cells would visit them, each one's candidates in
    // increasing order (its forward ranges'), those of its own layer first.
    grid.for_each_layer_apart(
        [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_end) {
          clear(z, begin, end, next_end);
          const std::uint32_t* at = layers_[std::size_t(z)].data();
          for (std::uint32_t i = begin; i < end; ++i) {
            home(i, [&](auto&& candidate) {
              std::uint32_t m = 1;
              for (; m <= at[0] && at[m] < end; ++m) candidate(at[m], nullptr, ax, ay, az);
              for (; m <= at[0]; ++m) candidate(at[m], nullptr, bx, by, bz);
            });
            at += 1 + at[0];
          }
        },
        last);
  } else {
    grid.for_each_layer_apart(
        [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_end) {
          clear(z, begin, end, next_end);
          std::vector<std::uint32_t>* list = kListing ? &layers_[std::size_t(z)] : nullptr;
          grid.for_each_cell_of_layer(
              z, [&](std::uint32_t cell, std::uint32_t cell_begin, std::uint32_t cell_end) {
                for (std::uint32_t i = cell_begin; i < cell_end; ++i) {
                  std::size_t at = 0;
                  if constexpr (kListing) at = list->size(), list->push_back(0);
                  home(i, [&](auto&& candidate) {
                    grid.for_each_forward_range(cell, i + 1, [&](std::uint32_t jb, std::uint32_t je) {
                      // a range lies wholly in one layer
                      if (jb < end)
                        for (std::uint32_t j = jb; j < je; ++j) candidate(j, list, ax, ay, az);
                      else
                        for (std::uint32_t j = jb; j < je; ++j) candidate(j, list, bx, by, bz);
                    });
                  });
                  if constexpr (kListing) (*list)[at] = std::uint32_t(list->size() - at - 1);
                }
              });
        },
        last);
  }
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
