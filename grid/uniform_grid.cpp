#include "grid/uniform_grid.h"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "core/error.h"

namespace forcelab {

namespace {
// 2^28 cells is 1 GiB of offsets: far beyond any sensible domain-to-radius ratio.
constexpr double kMaxCells = 268435456.0;
}  // namespace

UniformGrid::UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float min_cell_size) : min_(box_min) {
  if (!(min_cell_size > 0.0f) || !std::isfinite(min_cell_size))
    throw InputError(fmt::format("grid cell size must be positive and finite, got {}", min_cell_size));
  double cells = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double extent = double(box_max[a]) - double(box_min[a]);
    if (!(extent > 0.0) || !std::isfinite(extent))
      throw InputError(fmt::format("domain: max must exceed min on every axis (axis {}: {} .. {})", "xyz"[a],
                                   box_min[a], box_max[a]));
    // floor: the cell edge extent/n is never below the requested size (except on an axis narrower than one
    // cell, where the single cell holds everything). The 1e-4 margin covers coord()'s float rounding, whose
    // absolute error in cells grows with the coordinate: ~6e-8 n, below the margin for n < 1600 cells.
    const double n = std::max(1.0, std::floor(extent / (double(min_cell_size) * (1.0 + 1e-4))));
    cells *= n;
    if (cells > kMaxCells)
      throw InputError(fmt::format("domain: {:g} m wide on axis {} needs too many grid cells of {:g} m",
                                   extent, "xyz"[a], min_cell_size));
    n_[a] = static_cast<int>(n);
    inv_[a] = static_cast<float>(n / extent);
  }
  cell_start_.assign(static_cast<std::size_t>(cells) + 1, 0u);
}

void UniformGrid::build(ParticleSet& p) {
  const std::size_t n = p.size();
  const std::size_t ncell = cell_count();
  cell_.resize(n);
  order_.resize(n);

#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) cell_[i] = cell_of(p.x[i], p.y[i], p.z[i]);

  // Counting sort, stable in memory order: histogram, exclusive prefix sum, scatter.
  std::fill(cell_start_.begin(), cell_start_.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[cursor_[cell_[i]]++] = static_cast<std::uint32_t>(i);

  // Ties by id: within a cell, insertion sort (cells hold a handful of particles, nearly sorted already
  // because the previous build left memory in (cell, id) order). This makes the order, and so every
  // floating-point sum, independent of the order the particles came in.
  const std::uint32_t* ids = p.id.data();
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < ncell; ++c) {
    for (std::uint32_t k = cell_start_[c] + 1; k < cell_start_[c + 1]; ++k) {
      const std::uint32_t moving = order_[k];
      std::uint32_t m = k;
      while (m > cell_start_[c] && ids[order_[m - 1]] > ids[moving]) {
        order_[m] = order_[m - 1];
        --m;
      }
      order_[m] = moving;
    }
  }
  p.reorder(order_);
}

}  // namespace forcelab
