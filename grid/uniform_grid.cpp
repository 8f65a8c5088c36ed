#include "grid/uniform_grid.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <fmt/core.h>
#include <omp.h>

#include "core/error.h"

namespace forcelab {

namespace {
// 2^28 cells is 1 GiB of offsets: far beyond any sensible domain-to-radius ratio.
constexpr double kMaxCells = 268435456.0;

// The t-th of `parts` near-equal chunks of [0, n).
std::pair<std::size_t, std::size_t> chunk(std::size_t n, int t, int parts) {
  return {n * std::size_t(t) / std::size_t(parts), n * std::size_t(t + 1) / std::size_t(parts)};
}
}  // namespace

UniformGrid::UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float radius, float skin, int split_x)
    : box_min_(box_min),
      box_max_(box_max),
      cell_size_(radius + skin),
      reach_(cell_size_ * (1.0f + 1e-4f)),
      skin_(skin),
      split_x_(split_x) {
  if (!(radius > 0.0f) || !std::isfinite(cell_size_) || !(skin >= 0.0f) || split_x < 1)
    throw InputError(fmt::format(
        "grid: radius must be positive, the skin non-negative and split_x at least 1, got {}, {} and {}",
        radius, skin, split_x));
  for (int a = 0; a < 3; ++a)
    if (!(double(box_max[a]) - double(box_min[a]) > 0.0) || !std::isfinite(box_max[a] - box_min[a]))
      throw InputError(fmt::format("domain: max must exceed min on every axis (axis {}: {} .. {})", "xyz"[a],
                                   box_min[a], box_max[a]));
  // The grid never covers more than the domain, so this bounds every later fit.
  double cells = 1.0;
  for (int a = 0; a < 3; ++a) {
    cells *= std::max(
        1.0, std::floor((double(box_max[a]) - double(box_min[a])) / cell_size_ * (a == 0 ? split_x : 1)));
    if (cells > kMaxCells)
      throw InputError(fmt::format("domain: {:g} m wide on axis {} needs too many grid cells of {:g} m",
                                   double(box_max[a]) - double(box_min[a]), "xyz"[a], cell_size_));
  }
  fit(box_min, box_max);
}

void UniformGrid::fit(const Vec3f& lo, const Vec3f& hi) {
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double extent = std::max(double(hi[a]) - double(lo[a]), double(cell_size_));
    // floor: the cell edge extent/n is never below the requested size (except on an axis narrower than one
    // cell, where the single cell holds everything). The 1e-4 margin covers coord()'s float rounding, whose
    // absolute error in cells grows with the coordinate: ~6e-8 n, below the margin for n < 1600 cells.
    const double edge = a == 0 ? double(cell_size_) / split_x_ : double(cell_size_);
    const double n = std::max(1.0, std::floor(extent / (edge * (1.0 + 1e-4))));
    min_[a] = lo[a];
    n_[a] = static_cast<int>(n);
    inv_[a] = static_cast<float>(n / extent);
    cells *= std::size_t(n);
  }
  cell_start_.resize(cells + 1);
}

// Whether some particle is no longer in the cell it was binned into. Each thread scans its chunk in blocks
// and all stop at the first block that finds one, so a scene in motion pays for a few blocks, not a pass.
bool UniformGrid::left_cells(const ParticleSet& p) const {
  constexpr std::size_t kBlock = 4096;
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const std::uint32_t* binned = particle_cell_.data();
  const std::size_t n = p.size();
  std::atomic<bool> left{false};
#pragma omp parallel
  {
    const auto [pb, pe] = chunk(n, omp_get_thread_num(), omp_get_num_threads());
    for (std::size_t b = pb; b < pe && !left.load(std::memory_order_relaxed); b += kBlock) {
      const std::size_t e = std::min(pe, b + kBlock);
      int moved = 0;
#pragma omp simd reduction(| : moved)
      for (std::size_t i = b; i < e; ++i) moved |= cell_of(x[i], y[i], z[i]) != binned[i];
      if (moved) left.store(true, std::memory_order_relaxed);
    }
  }
  return left.load();
}

bool UniformGrid::update(ParticleSet& p) {
  bool stale = builds_ == 0 || particle_cell_.size() != p.size();
  if (!stale && skin_ == 0.0f) {
    stale = left_cells(p);
  } else if (!stale) {
    const float limit2 = 0.25f * skin_ * skin_;  // (skin/2)^2
    const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
    const float *bx = built_x_.data(), *by = built_y_.data(), *bz = built_z_.data();
    const auto n = static_cast<std::int64_t>(p.size());
    int moved = 0;
#pragma omp parallel for simd schedule(static) reduction(| : moved)
    for (std::int64_t i = 0; i < n; ++i) {
      const float dx = x[i] - bx[i], dy = y[i] - by[i], dz = z[i] - bz[i];
      // !(d2 <= limit2) also catches NaN, which must not keep stale cells
      moved |= !(dx * dx + dy * dy + dz * dz <= limit2);
    }
    stale = moved != 0;
  }
  if (stale) build(p);
  return stale;
}

// A parallel counting sort that is stable in memory order, so its result does not depend on the thread
// count: thread t histograms its chunk of particles, the offsets of (cell c, thread t) are the prefix sum
// over c-major, t-minor order, and each thread scatters its chunk from its own offsets.
void UniformGrid::build(ParticleSet& p) {
  // Cover only the particles' bounding box (within the domain): cells where no particle is cost memory and
  // time in every pass over the cells. Min and max are exact, so the fit is the same for any thread count.
  Vec3f lo = box_max_, hi = box_min_;
  {
    const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
    const auto n = static_cast<std::int64_t>(p.size());
    float lx = lo[0], ly = lo[1], lz = lo[2], hx = hi[0], hy = hi[1], hz = hi[2];
#pragma omp parallel for simd schedule(static) reduction(min : lx, ly, lz) reduction(max : hx, hy, hz)
    for (std::int64_t i = 0; i < n; ++i) {
      // written so that NaN changes nothing (coord() bins it into cell 0)
      lx = x[i] < lx ? x[i] : lx, ly = y[i] < ly ? y[i] : ly, lz = z[i] < lz ? z[i] : lz;
      hx = x[i] > hx ? x[i] : hx, hy = y[i] > hy ? y[i] : hy, hz = z[i] > hz ? z[i] : hz;
    }
    lo = {lx, ly, lz}, hi = {hx, hy, hz};
  }
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(lo[a], box_min_[a]);
    hi[a] = std::min(hi[a], box_max_[a]);
    if (!(hi[a] >= lo[a])) lo[a] = box_min_[a], hi[a] = box_max_[a];  // no particle inside on this axis
  }
  fit(lo, hi);

  const std::size_t n = p.size(), ncell = cell_count();
  const int threads = omp_get_max_threads();
  cell_.resize(n);
  order_.resize(n);
  particle_cell_.resize(n);
  counts_.resize(std::size_t(threads) * ncell);
  chunk_total_.resize(std::size_t(threads));
  const std::uint32_t* ids = p.id.data();

#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    std::uint32_t* mine = counts_.data() + std::size_t(t) * ncell;
    std::fill(mine, mine + ncell, 0u);
    const auto [pb, pe] = chunk(n, t, nt);
    const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
    std::uint32_t* cells = cell_.data();
#pragma omp simd
    for (std::size_t i = pb; i < pe; ++i) cells[i] = cell_of(x[i], y[i], z[i]);
    for (std::size_t i = pb; i < pe; ++i) ++mine[cells[i]];
#pragma omp barrier
    const auto [cb, ce] = chunk(ncell, t, nt);
    std::uint32_t total = 0;
    for (std::size_t c = cb; c < ce; ++c)
      for (int u = 0; u < nt; ++u) total += counts_[std::size_t(u) * ncell + c];
    chunk_total_[std::size_t(t)] = total;
#pragma omp barrier
    std::uint32_t offset = 0;
    for (int u = 0; u < t; ++u) offset += chunk_total_[std::size_t(u)];
    for (std::size_t c = cb; c < ce; ++c) {
      cell_start_[c] = offset;
      for (int u = 0; u < nt; ++u) {
        std::uint32_t& k = counts_[std::size_t(u) * ncell + c];
        const std::uint32_t count = k;
        k = offset;  // from here on: thread u's scatter cursor in cell c
        offset += count;
      }
    }
    if (t == nt - 1) cell_start_[ncell] = static_cast<std::uint32_t>(n);
#pragma omp barrier
    for (std::size_t i = pb; i < pe; ++i) order_[mine[cell_[i]]++] = static_cast<std::uint32_t>(i);
#pragma omp barrier
    // Ties by id: insertion sort within each cell (a handful of particles, nearly sorted already since the
    // previous build left memory in (cell, id) order). This makes the order, and so every floating-point
    // sum, independent of the order the particles came in.
    for (std::size_t c = cb; c < ce; ++c) {
      const std::uint32_t first = cell_start_[c], last = cell_start_[c + 1];
      for (std::uint32_t k = first + 1; k < last; ++k) {
        const std::uint32_t moving = order_[k];
        std::uint32_t m = k;
        while (m > first && ids[order_[m - 1]] > ids[moving]) {
          order_[m] = order_[m - 1];
          --m;
        }
        order_[m] = moving;
      }
      for (std::uint32_t k = first; k < last; ++k) particle_cell_[k] = static_cast<std::uint32_t>(c);
    }
  }
  p.reorder_state(order_);  // evaluations recompute the rest after the sort
  if (skin_ > 0.0f) built_x_ = p.x, built_y_ = p.y, built_z_ = p.z;
  ++builds_;
  static std::atomic<std::uint64_t> generations{0};
  generation_ = ++generations;
}

}  // namespace forcelab
