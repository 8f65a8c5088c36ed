#pragma once
// UniformGrid: a regular lattice of cells over the particles, cell edge >= the interaction radius plus the
// Verlet skin (along x, >= 1/split_x of it, searched split_x cells either side), so every neighbour of a
// particle lies in the block of cells around its own.
//
// build() computes each particle's cell, counting-sorts the particles by cell (ties by kind, fluid first,
// then by id, so the order is canonical whatever the input order) and reorders every ParticleSet column by
// that one permutation. The result is the seed's F and L arrays: cell c holds particles first(c) .. end(c) -
// 1, contiguous in memory, and since cells are numbered x fastest, the cells of a row along x are one
// contiguous range too: a neighbour search visits at most 9 ranges, not 27 (or more) cells.
//
// update() rebuilds only when needed: with a skin s > 0, the cells stay valid until some particle has moved
// more than s/2 since the last build (two particles then close by less than the radius were less than
// radius + s apart at the build, so in adjacent cells). Each particle searches around the cell it was
// binned into, not the one it has drifted to. Without a skin they stay valid while every particle is still
// in the cell it was binned into (cells are no smaller than the radius, so two particles closer than it
// are then in adjacent cells): a scene at rest keeps its cells.
//
// The cells cover the particles' bounding box at the last build (clipped to the domain box), not the whole
// domain. A particle outside the cells is binned into the nearest border cell. Clamping is non-expanding, so
// two particles closer than a cell edge still land in the same or adjacent cells: the search stays exact and
// never indexes outside the grid.
//
// Along a periodic axis (Periodic, domain.periodic) the cells cover the whole domain and wrap: the search
// ranges of a cell at one face go on into the cells at the other, and every offset between two particles
// that the grid hands out is taken to its minimum image. build() wraps the positions into the box; between
// builds a particle may lie up to skin/2 past a periodic face (without a skin, leaving the box rebuilds).
// A periodic axis needs at least 3 cells (2 split_x + 1 along x), and an even number along z, at least 4, so
// that the layer schedule's parities alternate all the way round (LayerSchedule).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "core/particle_set.h"
#include "core/state_io.h"
#include "grid/halo.h"

namespace forcelab {

// The domain's periodic axes as the pair loops use them: along a periodic axis a particle leaving the box
// [min, max) at one face comes back at the other, and the offset d between two particles is taken to its
// minimum image, d - L for d > L/2 and d + L for d < -L/2 (L = max - min: the interaction radius is less
// than L/3, so no pair within it is ambiguous).
struct Periodic {
  std::array<bool, 3> axes{};
  Vec3f min{}, max{}, length{};
  Vec3f inverse{};  // 1/L on a periodic axis (the passes' vectors: d - L round(d/L), the same value)
  // L/2 on a periodic axis, +inf on the others, so that image() leaves those alone without a branch.
  Vec3f half{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
             std::numeric_limits<float>::infinity()};

  Periodic() = default;
  Periodic(const Vec3f& box_min, const Vec3f& box_max, const std::array<bool, 3>& periodic);
  bool any() const { return axes[0] || axes[1] || axes[2]; }
  float image(float d, int a) const { return d > half[a] ? d - length[a] : d < -half[a] ? d + length[a] : d; }
  // The same in double precision (a reference evaluation), with L widened.
  double image(double d, int a) const {
    if (!axes[a]) return d;
    const double l = length[a];
    return d > 0.5 * l ? d - l : d < -0.5 * l ? d + l : d;
  }
  // x brought into [min, max) along a periodic axis: unchanged inside the box, so a particle that has not
  // crossed a face keeps its bits; NaN stays NaN.
  float wrap(float x, int a) const;
};

class UniformGrid {
 public:
  // split_x: cells are (radius + skin) / split_x long along x and a row spans split_x cells either side, so a
  // row is (2 + 1/split_x) search sizes long instead of 3: fewer candidates, more cells.
  // periodic: the domain's periodic axes; throws InputError where one is too short for the cells it needs.
  UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float radius, float skin = 0.0f, int split_x = 1,
              const std::array<bool, 3>& periodic = {});

  // Sorts the particles into cells; afterwards their memory order is (cell, kind, id). Only the state is
  // reordered (ParticleSet::reorder_state): the acceleration and derived columns are stale until the next
  // evaluation, which is what every build is for.
  void build(ParticleSet& p);
  // Builds if the particles have moved too far for the current cells (moved_too_far, over all of them);
  // returns whether it did.
  bool update(ParticleSet& p);
  // The same for a caller that has run moved_too_far on every particle since the positions last changed:
  // `moved` is whether some range found one.
  bool update(ParticleSet& p, bool moved);
  // Whether some particle of [begin, end) has moved too far for the current cells: with a skin, more than
  // skin/2 since the last build; without, out of the cell it was binned into (clamped, as coord() clamps).
  // True before the first build. Reads only, on the calling thread: for a loop that has just moved these
  // particles (an integrator's drift just before an evaluation, Simulation) to check them in its own pass.
  bool moved_too_far(const ParticleSet& p, std::size_t begin, std::size_t end) const;
  // build() and moved_too_far() as compiled for one SIMD target (uniform_grid.cpp), which they call for the
  // chosen one; not for other callers.
  template <std::int64_t kTarget>
  void build_for(ParticleSet& p);
  template <std::int64_t kTarget>
  bool moved_too_far_for(const ParticleSet& p, std::size_t begin, std::size_t end) const;
  // The box the builds cover instead of their particles' bounding box (clipped to the domain as that is):
  // on a rank of an mpirun, every rank's particles' box, so that the ranks' cells are the one process's;
  // nullopt (the default): the particles' own.
  void set_cover(const std::optional<std::pair<Vec3f, Vec3f>>& cover) { cover_ = cover; }
  // Lays the cells over the cover as the next build will, for a caller that needs their layers first (the
  // cells' particle ranges are invalid until that build).
  void fit_cover();
  // The ghost layers of a rank's grid (grid/halo.h), or null; every pair pass refreshes through it.
  void set_halo(const Halo* halo) { halo_ = halo; }
  const Halo* halo() const { return halo_; }
  long builds() const { return builds_; }
  // Different for every build of every grid (0 before the first): what a model that keeps something of
  // the cells between evaluations compares to know they are the same cells, holding the same particles.
  std::uint64_t generation() const { return generation_; }
  // Whether the cells were built at the positions last checked: no update() has kept them since the last
  // build, so every particle is where it was binned (for a model that keeps data made at a build).
  bool just_built() const { return just_built_; }
  std::array<int, 3> dims() const { return n_; }
  std::size_t cell_count() const { return cell_start_.size() - 1; }
  Vec3f cell_size() const { return {1.0f / inv_[0], 1.0f / inv_[1], 1.0f / inv_[2]}; }
  float skin() const { return skin_; }
  int split_x() const { return split_x_; }
  const Periodic& periodic() const { return periodic_; }

  // A distributed run's grid (engine/decomposition.h) as one process's, for checkpoints: each particle's
  // cell and position at the last build, of [begin, end), packed; with every rank's rows in memory order,
  // the grid those rows make (the cells' ranges counted again from them); and, for a rank resuming, the
  // grid of the particles [begin, end) alone, a window of whole layers of this one (their order kept).
  std::vector<float> build_rows(std::uint32_t begin, std::uint32_t end) const;
  void set_build_rows(const std::vector<float>& rows);
  void keep_window(std::uint32_t begin, std::uint32_t end);
  // The cells as the last build left them, with the positions of that build (a checkpoint). load() takes
  // a new generation: the cells are the same, but no other grid's data can be taken for them.
  void save(StateWriter& w) const;
  void load(StateReader& r);

  // Cell coordinate along one axis, clamped to the grid (NaN goes to cell 0). Branch-free, so that a loop
  // over particles vectorises: clamped in float first (so the conversion cannot overflow), then in int.
  int coord(float v, int axis) const {
    const float f = (v - min_[axis]) * inv_[axis];
    const float g = std::min(f >= 0.0f ? f : 0.0f, static_cast<float>(n_[axis]));
    return std::min(static_cast<int>(g), n_[axis] - 1);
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

  // The ranges around the cell particle i was binned into, less the rows that no neighbour of i can be
  // in: a corner row (one cell off in both y and z) lies wholly beyond the search size from i about a
  // fifth of the time. The test uses i's current position against the rows' bounds, with the reach of
  // radius + skin (a particle drifts at most skin/2 from where it was binned) and the grid's 1e-4 margin.
  template <class Range>
  inline void for_each_neighbour_range(const ParticleSet& p, std::uint32_t i, Range&& range) const {
    const std::uint32_t c = particle_cell_[i];
    const int cy = int((c / std::uint32_t(n_[0])) % std::uint32_t(n_[1]));
    const int cz = int(c / std::uint32_t(n_[0] * n_[1]));
    // Distance along y (z) from i to the row one cell below or above: to that row's near face.
    const float ey = (p.y[i] - min_[1]) * inv_[1] - float(cy), ez = (p.z[i] - min_[2]) * inv_[2] - float(cz);
    const float gap_y[3] = {ey / inv_[1], 0.0f, (1.0f - ey) / inv_[1]};
    const float gap_z[3] = {ez / inv_[2], 0.0f, (1.0f - ez) / inv_[2]};
    const float reach2 = reach_ * reach_;
    for_each_row(c, [&](int oy, int oz, std::uint32_t b, std::uint32_t e) {
      const float dy = gap_y[oy + 1], dz = gap_z[oz + 1];
      if (dy * dy + dz * dz < reach2) range(b, e);
    });
  }

  // Calls row(oy, oz, begin, end) for the rows of cells around cell c, offset oy, oz in {-1, 0, 1} along y
  // and z: the cells [begin, end) of each, split_x either side of c along x (two such ranges where a row
  // wraps along a periodic x, the part at the far end first). Every neighbour of a particle of c is in them.
  template <class Row>
  inline void for_each_row_of_cells(std::uint32_t c, Row&& row) const {
    const int nx = n_[0], ny = n_[1], nz = n_[2];
    const int cx = int(c % std::uint32_t(nx)), cy = int((c / std::uint32_t(nx)) % std::uint32_t(ny));
    const int cz = int(c / std::uint32_t(nx * ny));
    if (periodic_.any()) {
      for (int oz = -1; oz <= 1; ++oz)
        for (int oy = -1; oy <= 1; ++oy) {
          const int gy = wrapped(cy + oy, 1), gz = wrapped(cz + oz, 2);
          if (gy >= 0 && gz >= 0)
            cells_of_row(gy, gz, cx - split_x_, cx + split_x_,
                         [&](std::uint32_t b, std::uint32_t e) { row(oy, oz, b, e); });
        }
      return;
    }
    const int x0 = cx >= split_x_ ? cx - split_x_ : 0, x1 = cx + split_x_ < nx ? cx + split_x_ : nx - 1;
    for (int gz = cz > 0 ? cz - 1 : 0; gz <= (cz + 1 < nz ? cz + 1 : cz); ++gz)
      for (int gy = cy > 0 ? cy - 1 : 0; gy <= (cy + 1 < ny ? cy + 1 : cy); ++gy) {
        const std::uint32_t first_cell = cell_index(0, gy, gz);
        row(gy - cy, gz - cz, first_cell + std::uint32_t(x0), first_cell + std::uint32_t(x1) + 1);
      }
  }

  // Half of the ranges around cell c, for a pair loop that applies each pair to both of its particles:
  // first c's own row from index `from` (a particle of c, or c's end) to the row's end, then the (up to) 4
  // rows after it in memory, whole: one cell on along y in c's layer, and the 3 of the next layer along z.
  // Every range but the first lies wholly after c. Met from both of its cells, a pair of cells in reach
  // is in the forward ranges of exactly one, the earlier.
  template <class Range>
  inline void for_each_forward_range(std::uint32_t c, std::uint32_t from, Range&& range) const {
    if (periodic_.any()) [[unlikely]]  // out of line: the closed grid's search stays as compact as it was
      return forward_ranges_wrapped(c, from, range);
    const int nx = n_[0], ny = n_[1], nz = n_[2];
    const int cx = int(c % std::uint32_t(nx)), cy = int((c / std::uint32_t(nx)) % std::uint32_t(ny));
    const int cz = int(c / std::uint32_t(nx * ny));
    const int x0 = cx >= split_x_ ? cx - split_x_ : 0, x1 = cx + split_x_ < nx ? cx + split_x_ : nx - 1;
    auto row = [&](int gy, int gz) {
      const std::uint32_t first_cell = cell_index(0, gy, gz);
      range(cell_start_[first_cell + x0], cell_start_[first_cell + x1 + 1]);
    };
    range(from, cell_start_[cell_index(x1, cy, cz) + 1]);
    if (cy + 1 < ny) row(cy + 1, cz);
    if (cz + 1 < nz)
      for (int gy = cy > 0 ? cy - 1 : 0; gy <= (cy + 1 < ny ? cy + 1 : cy); ++gy) row(gy, cz + 1);
  }
  // The most ranges for_each_forward_range hands out: 5, and twice as many where a row wraps along x.
  static constexpr int kMaxForwardRanges = 10;
  // The most ranges for_each_row_of_cells hands out: one a row of 9, two where a row wraps along x.
  static constexpr int kMaxRowRanges = 18;

  // The first particle of layer z of cells along z (z = dims()[2]: the end of the last layer): a layer's
  // particles are [layer_begin(z), layer_begin(z + 1)). z past the last layer is clamped to the end.
  std::uint32_t layer_begin(int z) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    return cell_start_[std::uint32_t(std::min(z, n_[2])) * per_layer];
  }

  // visit(c, begin, end) for every non-empty cell c of layer z along z, holding particles [begin, end),
  // in cell order, on the calling thread.
  template <class Visit>
  void for_each_cell_of_layer(int z, Visit&& visit) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    for (std::uint32_t c = std::uint32_t(z) * per_layer, stop = c + per_layer; c < stop; ++c)
      if (cell_start_[c] < cell_start_[c + 1]) visit(c, cell_start_[c], cell_start_[c + 1]);
  }

  // Calls f(j, dx, dy, dz, r2) for every particle j with r2 = |x_j - x|^2 < radius2 (radius2 no larger
  // than the interaction radius squared), where (dx, dy, dz) = x_j - x: a search around a point.
  template <class F>
  inline void for_each_near(const ParticleSet& p, const Vec3f& x, float radius2, F&& f) const {
    for_each_row(cell_of(x[0], x[1], x[2]), [&](int, int, std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const float dx = periodic_.image(p.x[j] - x[0], 0), dy = periodic_.image(p.y[j] - x[1], 1),
                    dz = periodic_.image(p.z[j] - x[2], 2);
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < radius2) f(j, dx, dy, dz, r2);
      }
    });
  }

  // Calls f(j, dx, dy, dz, r2) for every particle j (i itself included) with r2 = |x_j - x_i|^2 < radius2,
  // where (dx, dy, dz) = x_j - x_i. Inlined into the caller: no indirect call per pair.
  template <class F>
  inline void for_each_neighbour(const ParticleSet& p, std::uint32_t i, float radius2, F&& f) const {
    const float xi = p.x[i], yi = p.y[i], zi = p.z[i];
    const float* px = p.x.data();
    const float* py = p.y.data();
    const float* pz = p.z.data();
    for_each_neighbour_range(p, i, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const float dx = periodic_.image(px[j] - xi, 0), dy = periodic_.image(py[j] - yi, 1),
                    dz = periodic_.image(pz[j] - zi, 2);
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < radius2) f(j, dx, dy, dz, r2);
      }
    });
  }

 private:
  // Calls row(oy, oz, begin, end) for the rows of cells around cell c, offset oy, oz in {-1, 0, 1} along y
  // and z, each row the contiguous index range of the particles of the cells split_x either side along x.
  template <class Row>
  inline void for_each_row(std::uint32_t c, Row&& row) const {
    for_each_row_of_cells(c, [&](int oy, int oz, std::uint32_t b, std::uint32_t e) {
      row(oy, oz, cell_start_[b], cell_start_[e]);
    });
  }

  // Cell coordinate g (one cell past the grid at most) along axis a of a grid that wraps: brought round
  // along a periodic axis, -1 past the end of any other.
  int wrapped(int g, int a) const {
    if (g >= 0 && g < n_[a]) return g;
    if (!periodic_.axes[a]) return -1;
    return g < 0 ? g + n_[a] : g - n_[a];
  }
  // range(begin, end) for the cells x0 .. x1 of row (gy, gz): one range, or two where the row wraps along a
  // periodic x (the part at the far end first); clipped to the grid along another x.
  template <class Range>
  inline void cells_of_row(int gy, int gz, int x0, int x1, Range&& range) const {
    const int nx = n_[0];
    const std::uint32_t first_cell = cell_index(0, gy, gz);
    if (!periodic_.axes[0]) x0 = std::max(x0, 0), x1 = std::min(x1, nx - 1);
    if (x0 < 0) {
      range(first_cell + std::uint32_t(nx + x0), first_cell + std::uint32_t(nx));
      x0 = 0;
    }
    if (x1 >= nx) {
      range(first_cell + std::uint32_t(x0), first_cell + std::uint32_t(nx));
      range(first_cell, first_cell + std::uint32_t(x1 - nx + 1));
      return;
    }
    range(first_cell + std::uint32_t(x0), first_cell + std::uint32_t(x1 + 1));
  }
  // The same for the particles of those cells.
  template <class Range>
  inline void row_cells(int gy, int gz, int x0, int x1, Range&& range) const {
    cells_of_row(gy, gz, x0, x1,
                 [&](std::uint32_t b, std::uint32_t e) { range(cell_start_[b], cell_start_[e]); });
  }
  // for_each_forward_range on a grid with a periodic axis: the same rows, brought round where they pass a
  // periodic face. On such a grid every pair of cells within reach is still in the forward ranges of one of
  // them only, since a periodic axis has at least 3 cells (2 split_x + 1 along x).
  template <class Range>
  [[gnu::noinline]] void forward_ranges_wrapped(std::uint32_t c, std::uint32_t from, Range&& range) const {
    const int nx = n_[0], ny = n_[1];
    const int cx = int(c % std::uint32_t(nx)), cy = int((c / std::uint32_t(nx)) % std::uint32_t(ny));
    const int cz = int(c / std::uint32_t(nx * ny));
    // c's own row from `from` on: to the row's end, then round to its start along a periodic x.
    const int x1 = cx + split_x_;
    range(from, cell_start_[cell_index(std::min(x1, nx - 1), cy, cz) + 1]);
    if (x1 >= nx && periodic_.axes[0])
      range(cell_start_[cell_index(0, cy, cz)], cell_start_[cell_index(x1 - nx, cy, cz) + 1]);
    if (const int gy = wrapped(cy + 1, 1); gy >= 0) row_cells(gy, cz, cx - split_x_, x1, range);
    if (const int gz = wrapped(cz + 1, 2); gz >= 0)
      for (int oy = -1; oy <= 1; ++oy)
        if (const int gy = wrapped(cy + oy, 1); gy >= 0) row_cells(gy, gz, cx - split_x_, x1, range);
  }

  // Lays the cells over [lo, hi] (a part of the domain), cells no smaller than cell_size_.
  void fit(const Vec3f& lo, const Vec3f& hi);
  // fit over a bounding box, clipped to the domain (the whole domain along a periodic axis).
  void fit_box(Vec3f lo, Vec3f hi);
  void next_generation();

  Vec3f box_min_, box_max_;  // the domain
  Periodic periodic_;
  float cell_size_;  // radius + skin
  float reach_;      // cell_size_ with the 1e-4 margin: how far from a particle a row can matter
  Vec3f min_;        // the cells' origin: the particles' bounding box at the last build
  Vec3f inv_;        // cells per metre along each axis
  std::array<int, 3> n_;
  float skin_;
  int split_x_;
  long builds_ = 0;
  std::uint64_t generation_ = 0;
  bool just_built_ = false;
  std::optional<std::pair<Vec3f, Vec3f>> cover_;
  const Halo* halo_ = nullptr;
  std::vector<std::uint32_t> cell_start_;     // cell_count() + 1 offsets; the seed's F, with L = next F - 1
  std::vector<std::uint32_t> particle_cell_;  // cell of each particle, in memory order, at the last build
  std::vector<float> built_x_, built_y_, built_z_;  // positions at the last build (only with a skin)
  // build() scratch, kept to avoid reallocating every step:
  std::vector<std::uint32_t> cell_;    // cell of each particle in its pre-sort order
  std::vector<std::uint32_t> order_;   // the sorting permutation
  std::vector<std::uint32_t> counts_;  // per-thread histograms, then per-thread scatter cursors
  std::vector<std::uint32_t> chunk_total_;
};

}  // namespace forcelab
