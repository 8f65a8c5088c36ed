#pragma once
// UniformGrid: a regular lattice of cubic-ish cells over the domain box, cell edge >= the interaction radius,
// so every neighbour of a particle lies in its own cell or one of the 26 around it.
//
// build() computes each particle's cell, counting-sorts the particles by cell (ties by id, so the order is
// canonical whatever the input order) and reorders every ParticleSet column by that one permutation. The
// result is the seed's F and L arrays: cell c holds particles first(c) .. last(c), contiguous in memory, and
// since cells are numbered x fastest, the three cells of a row along x are one contiguous range too: a
// neighbour search visits 9 ranges, not 27 cells.
//
// A particle outside the box is binned into the nearest border cell. Clamping is non-expanding, so two
// particles closer than a cell edge still land in the same or adjacent cells: the search stays exact and
// never indexes outside the grid.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/particle_set.h"

namespace forcelab {

using Vec3f = std::array<float, 3>;

class UniformGrid {
 public:
  // Throws InputError when the box is empty or would need an unreasonable number of cells.
  UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float min_cell_size);

  // Sorts the particles into cells; afterwards their memory order is (cell, id).
  void build(ParticleSet& p);

  std::array<int, 3> dims() const { return n_; }
  std::size_t cell_count() const { return cell_start_.size() - 1; }
  Vec3f cell_size() const { return {1.0f / inv_[0], 1.0f / inv_[1], 1.0f / inv_[2]}; }

  // Cell coordinate along one axis, clamped to the grid (NaN goes to cell 0).
  int coord(float v, int axis) const {
    const float f = (v - min_[axis]) * inv_[axis];
    if (!(f >= 0.0f)) return 0;
    return f < static_cast<float>(n_[axis]) ? static_cast<int>(f) : n_[axis] - 1;
  }
  std::uint32_t cell_index(int cx, int cy, int cz) const {
    return static_cast<std::uint32_t>((cz * n_[1] + cy) * n_[0] + cx);
  }
  std::uint32_t cell_of(float x, float y, float z) const {
    return cell_index(coord(x, 0), coord(y, 1), coord(z, 2));
  }

  // The seed's F and L: particles of cell c are [first(c), end(c)), last(c) = end(c) - 1.
  std::uint32_t first(std::uint32_t c) const { return cell_start_[c]; }
  std::uint32_t end(std::uint32_t c) const { return cell_start_[c + 1]; }

  // Calls range(begin, end) for the (up to) 9 contiguous index ranges covering the 27 cells around the cell
  // that holds point (x, y, z).
  template <class Range>
  inline void for_each_neighbour_range(float x, float y, float z, Range&& range) const {
    const int cx = coord(x, 0), cy = coord(y, 1), cz = coord(z, 2);
    const int x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < n_[0] ? cx + 1 : cx;
    const int y0 = cy > 0 ? cy - 1 : 0, y1 = cy + 1 < n_[1] ? cy + 1 : cy;
    const int z0 = cz > 0 ? cz - 1 : 0, z1 = cz + 1 < n_[2] ? cz + 1 : cz;
    for (int gz = z0; gz <= z1; ++gz)
      for (int gy = y0; gy <= y1; ++gy) {
        const std::uint32_t row = cell_index(0, gy, gz);
        range(cell_start_[row + x0], cell_start_[row + x1 + 1]);
      }
  }

  // Calls f(j, dx, dy, dz, r2) for every particle j (i itself included) with r2 = |x_j - x_i|^2 < radius2,
  // where (dx, dy, dz) = x_j - x_i. Inlined into each model's pair loop: no indirect call per pair.
  template <class F>
  inline void for_each_neighbour(const ParticleSet& p, std::uint32_t i, float radius2, F&& f) const {
    const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
    const float* px = p.x.data();
    const float* py = p.y.data();
    const float* pz = p.z.data();
    for_each_neighbour_range(xi, yi, zi, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const float dx = px[j] - xi, dy = py[j] - yi, dz = pz[j] - zi;
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < radius2) f(j, dx, dy, dz, r2);
      }
    });
  }

 private:
  Vec3f min_;
  Vec3f inv_;  // cells per metre along each axis
  std::array<int, 3> n_;
  std::vector<std::uint32_t> cell_start_;  // cell_count() + 1 offsets; the seed's F, with L = next F - 1
  std::vector<std::uint32_t> cell_;        // scratch: cell of each particle before sorting
  std::vector<std::uint32_t> order_;       // scratch: the sorting permutation
  std::vector<std::uint32_t> cursor_;      // scratch: next free slot of each cell while scattering
};

}  // namespace forcelab
