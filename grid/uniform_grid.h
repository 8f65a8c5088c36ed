#pragma once
// UniformGrid: a regular lattice of cells over the particles, cell edge >= the interaction radius plus the
// Verlet skin (along x, >= 1/split_x of it, searched split_x cells either side), so every neighbour of a
// particle lies in the block of cells around its own.
//
// build() computes each particle's cell, counting-sorts the particles by cell (ties by id, so the order is
// canonical whatever the input order) and reorders every ParticleSet column by that one permutation. The
// result is the seed's F and L arrays: cell c holds particles first(c) .. end(c) - 1, contiguous in memory,
// and since cells are numbered x fastest, the cells of a row along x are one contiguous range too: a
// neighbour search visits at most 9 ranges, not 27 (or more) cells.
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
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include <omp.h>

#include "core/particle_set.h"

namespace forcelab {

using Vec3f = std::array<float, 3>;

class UniformGrid {
 public:
  // A first or last of for_each_layer that does nothing.
  struct NoRange {
    void operator()(std::uint32_t, std::uint32_t) const {}
  };

  // Throws InputError when the box is empty or would need an unreasonable number of cells.
  // split_x: cells are (radius + skin) / split_x long along x and a row spans split_x cells either side, so a
  // row is (2 + 1/split_x) search sizes long instead of 3: fewer candidates, more cells.
  UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float radius, float skin = 0.0f, int split_x = 1);

  // Sorts the particles into cells; afterwards their memory order is (cell, id). Only the state is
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

  // Half of the ranges around cell c, for a pair loop that applies each pair to both of its particles:
  // first c's own row from index `from` (a particle of c, or c's end) to the row's end, then the (up to) 4
  // rows after it in memory, whole: one cell on along y in c's layer, and the 3 of the next layer along z.
  // Every range but the first lies wholly after c. Met from both of its cells, a pair of cells in reach
  // is in the forward ranges of exactly one, the earlier.
  template <class Range>
  inline void for_each_forward_range(std::uint32_t c, std::uint32_t from, Range&& range) const {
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

  // Calls visit(c, begin, end) for every non-empty cell c, holding particles [begin, end) (or visit(c,
  // begin, end, z) with c's layer z, for a visit that takes four arguments), from inside an OpenMP parallel
  // region, for a pair loop that writes to the particles of c's forward ranges as well as
  // to c's own. A layer of cells along z goes to one thread whole, in cell order; the even layers run
  // first and, after a barrier, the odd ones. A visit writes only to its own layer and the next, so no two
  // visits that run at once write the same particle, and every particle's sums are added in the same
  // order for any number of threads. Each thread takes one contiguous run of the layers of a parity,
  // holding about its share of their work (layers_of): about the same run in both parities and every
  // step, and about the part of memory that the column loops give it (for_each_chunk), so its particles
  // stay in its own cache. A thread done with its run takes the layers still left of another's from
  // that run's end (Run), so a core slowed by something else holds the others up by one layer at most.
  // Which thread visits a layer changes no result.
  //
  // first(begin, end) is called on particle ranges [begin, end) before any visit writes to them (to clear
  // the sums), last(begin, end) once no visit writes to them any more (to finish them): each particle is
  // in one range of each, passed by the thread that visits the layers around it, in its cache. A visit
  // that reads only its forward ranges reads no particle of a range passed to last after that call either
  // (a visit that loads past its ranges, as sph's blocks do, may).
  template <class Visit, class First = NoRange, class Last = NoRange>
  void for_each_cell_in_layers(Visit&& visit, First&& first = {}, Last&& last = {}) const {
    for_each_layer(
        [&](int z, std::uint32_t, std::uint32_t) {
          for_each_cell_of_layer(z, [&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
            if constexpr (std::is_invocable_v<Visit&, std::uint32_t, std::uint32_t, std::uint32_t, int>)
              visit(c, begin, end, z);
            else
              visit(c, begin, end);
          });
        },
        first, last);
  }

  // visit(c, begin, end) for every non-empty cell c of layer z along z, holding particles [begin, end),
  // in cell order, on the calling thread.
  template <class Visit>
  void for_each_cell_of_layer(int z, Visit&& visit) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    for (std::uint32_t c = std::uint32_t(z) * per_layer, stop = c + per_layer; c < stop; ++c)
      if (cell_start_[c] < cell_start_[c + 1]) visit(c, cell_start_[c], cell_start_[c + 1]);
  }

  // The same order and threads, a layer at a time: visit(z, begin, end) for every layer z of cells, whose
  // particles are [begin, end), for a pass that needs the layers but not their cells; first and last as
  // above. Each visit is timed, and the next pass over these layers splits them by those times
  // (layers_of). An even layer's visit clears its own layer and the odd one above, which no visit has
  // written yet; after the barrier an odd layer's visit finishes its own layer and the even one above,
  // which no visit writes any more, and the thread that visits layer 1 finishes layer 0 first.
  template <class Visit, class First = NoRange, class Last = NoRange>
  void for_each_layer(Visit&& visit, First&& first = {}, Last&& last = {}) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    const int nz = n_[2], threads = omp_get_max_threads();
    auto begin_of = [&](int z) { return cell_start_[std::uint32_t(z) * per_layer]; };
    if (layer_seconds_.size() != std::size_t(nz)) layer_seconds_.clear();  // other layers: estimate
    timing_seconds_.assign(std::size_t(nz), 0.0);
    std::vector<Run> runs(2 * std::size_t(threads));
    for (int parity = 0; parity < 2; ++parity)
      for (int t = 0; t < threads; ++t)
        runs[std::size_t(parity * threads + t)].set(layers_of(parity, 2, t, threads), 2);
#pragma omp parallel num_threads(threads)
    {
      const int thread = omp_get_thread_num();
      for (int parity = 0; parity < 2; ++parity) {
        auto visit_layer = [&](int z) {
          const double start = omp_get_wtime();
          const std::uint32_t below = begin_of(z), here = begin_of(z + 1),
                              above = begin_of(std::min(z + 2, nz));
          if (parity == 0) first(below, above);
          if (z == 1) last(begin_of(0), begin_of(1));
          visit(z, below, here);
          if (parity == 1) last(below, above);
          timing_seconds_[std::size_t(z)] = omp_get_wtime() - start;
        };
        Run* run = runs.data() + parity * threads;
        for (int z; run[thread].take(true, z);) visit_layer(z);
        for (int other = 1; other < threads; ++other)
          for (int z; run[(thread + other) % threads].take(false, z);) visit_layer(z);
        if (parity == 0) {  // the odd layers wait for the even ones; the region's end waits for the odd
#pragma omp barrier
        }
      }
    }
    if (nz == 1) last(begin_of(0), begin_of(1));  // no odd layer to finish it
    layer_seconds_.swap(timing_seconds_);
  }

  // Every layer z of cells once, visit(z, begin, end, next_end), the particles of layer z being [begin, end)
  // and those of layer z + 1 [end, next_end), with no two layers' visits ordered: for a pair loop whose visit
  // of layer z writes to the particles of layer z and to sums of its own for those of layer z + 1, which no
  // other visit writes. last(begin, end) is called on each layer's particles once the visits of that layer
  // and the one below are done, by the thread that did the later of the two. Each thread takes one
  // contiguous run of the layers holding about its share of their work (layers_of), walks it front to back
  // (a layer's particles are still in cache from the visit of the one below), and then takes the layers
  // still left of another's run from that run's end (Run). Which thread visits a layer changes no result.
  // Each visit is timed, as for for_each_layer.
  template <class Visit, class Last = NoRange>
  void for_each_layer_apart(Visit&& visit, Last&& last = {}) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    const int nz = n_[2], threads = omp_get_max_threads();
    auto begin_of = [&](int z) { return cell_start_[std::uint32_t(std::min(z, nz)) * per_layer]; };
    if (layer_seconds_.size() != std::size_t(nz)) layer_seconds_.clear();
    timing_seconds_.assign(std::size_t(nz), 0.0);
    visits_done_.assign(std::size_t(nz), 0);
    std::vector<Run> runs(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) runs[std::size_t(t)].set(layers_of(0, 1, t, threads), 1);
#pragma omp parallel num_threads(threads)
    {
      const int thread = omp_get_thread_num();
      auto visit_layer = [&](int z) {
        const double start = omp_get_wtime();
        visit(z, begin_of(z), begin_of(z + 1), begin_of(z + 2));
        // Layer k needs the visits of k - 1 and k; the later one's thread finishes it (acq_rel: it then
        // sees the other visit's sums).
        for (int k = z; k <= z + 1 && k < nz; ++k)
          if (std::atomic_ref<int>(visits_done_[std::size_t(k)]).fetch_add(1, std::memory_order_acq_rel) +
                  1 ==
              (k == 0 ? 1 : 2))
            last(begin_of(k), begin_of(k + 1));
        timing_seconds_[std::size_t(z)] = omp_get_wtime() - start;
      };
      for (int z; runs[std::size_t(thread)].take(true, z);) visit_layer(z);
      for (int other = 1; other < threads; ++other)
        for (int z; runs[std::size_t((thread + other) % threads)].take(false, z);) visit_layer(z);
    }
    layer_seconds_.swap(timing_seconds_);
  }

  // A pair loop's block: one AVX-512 vector of floats. A block may load up to kLanes - 1 values past its
  // range, which the columns' slack keeps in bounds.
  static constexpr std::uint32_t kLanes = 16;
  static_assert(kLanes <= ParticleSet::kSlack);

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
        const float dx = px[j] - xi, dy = py[j] - yi, dz = pz[j] - zi;
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < radius2) f(j, dx, dy, dz, r2);
      }
    });
  }

 private:
  // Calls row(oy, oz, begin, end) for the rows of cells around cell c, offset oy, oz in {-1, 0, 1} along y
  // and z, each row the contiguous index range of the cells split_x either side along x.
  template <class Row>
  inline void for_each_row(std::uint32_t c, Row&& row) const {
    const int nx = n_[0], ny = n_[1], nz = n_[2];
    const int cx = int(c % std::uint32_t(nx)), cy = int((c / std::uint32_t(nx)) % std::uint32_t(ny));
    const int cz = int(c / std::uint32_t(nx * ny));
    const int x0 = cx >= split_x_ ? cx - split_x_ : 0, x1 = cx + split_x_ < nx ? cx + split_x_ : nx - 1;
    for (int gz = cz > 0 ? cz - 1 : 0; gz <= (cz + 1 < nz ? cz + 1 : cz); ++gz)
      for (int gy = cy > 0 ? cy - 1 : 0; gy <= (cy + 1 < ny ? cy + 1 : cy); ++gy) {
        const std::uint32_t first_cell = cell_index(0, gy, gz);
        row(gy - cy, gz - cz, cell_start_[first_cell + x0], cell_start_[first_cell + x1 + 1]);
      }
  }

  // The layers not yet visited of one thread's run, z = front, front + stride, ... < back (stride 2: the
  // layers of one parity): its own thread takes them from the front, a thread done with its own run from
  // the back.
  struct alignas(64) Run {
    std::atomic<std::uint64_t> span{0};  // front << 32 | back
    std::uint32_t stride = 1;
    void set(std::pair<int, int> layers, int step) {
      span.store(std::uint64_t(std::uint32_t(layers.first)) << 32 | std::uint32_t(layers.second));
      stride = std::uint32_t(step);
    }
    bool take(bool from_front, int& z) {
      std::uint64_t s = span.load(std::memory_order_relaxed);
      for (;;) {
        const std::uint32_t front = std::uint32_t(s >> 32), back = std::uint32_t(s);
        if (front >= back) return false;
        const std::uint64_t next = from_front ? std::uint64_t(front + stride) << 32 | back
                                              : std::uint64_t(front) << 32 | (back - stride);
        if (span.compare_exchange_weak(s, next, std::memory_order_relaxed)) {
          z = int(from_front ? front : back - stride);
          return true;
        }
      }
    }
  };

  // The layers z0, z0 + stride, ... < z1 that thread `thread` of `threads` visits: the layers z_first,
  // z_first + stride, ... (all, or those of one parity) cut into contiguous runs of about equal work. The
  // work of a layer is the time its visit took in the last pass over these layers, whatever the pass: the
  // passes differ in cost per pair more than in how it spreads over the layers, and the times take in what no
  // count does (how many particles of a cell share a block, how full a row's blocks are, a core slower than
  // the other). Before any pass it is estimated: a visit to a cell of layer z meets, per particle, the rest
  // of its own row and one more row of layer z and three rows of layer z + 1, so n(z) (n(z) + 2 n(z + 1)), n
  // the layers' particle counts (on the seed's lattice this weighs a layer of one particle layer instead of
  // two at 0.47 to 0.65 of a full one, where its visits took 0.62 to 0.86 of the time).
  std::pair<int, int> layers_of(int z_first, int stride, int thread, int threads) const {
    const std::uint32_t per_layer = std::uint32_t(n_[0]) * std::uint32_t(n_[1]);
    auto count = [&](int z) -> double {
      if (z >= n_[2]) return 0.0;
      return cell_start_[std::uint32_t(z + 1) * per_layer] - cell_start_[std::uint32_t(z) * per_layer];
    };
    const bool timed = layer_seconds_.size() == std::size_t(n_[2]);
    auto work = [&](int z) {
      return timed ? layer_seconds_[std::size_t(z)] : count(z) * (count(z) + 2.0 * count(z + 1));
    };
    double total = 0.0;
    for (int z = z_first; z < n_[2]; z += stride) total += work(z);
    const double lo = total * thread / threads, hi = total * (thread + 1) / threads;
    // Layer z goes to the thread whose [lo, hi) holds the middle of its work, the last thread taking what
    // lies at the very end: contiguous runs, every layer in exactly one.
    int z0 = 0, z1 = 0;
    double before = 0.0;
    for (int z = z_first; z < n_[2]; z += stride) {
      const double w = work(z), middle = before + 0.5 * w;
      if (middle >= lo && (middle < hi || thread == threads - 1)) {
        if (z1 == 0) z0 = z;
        z1 = z + stride;
      }
      before += w;
    }
    return {z0, z1};
  }

  // Lays the cells over [lo, hi] (a part of the domain), cells no smaller than cell_size_.
  void fit(const Vec3f& lo, const Vec3f& hi);

  Vec3f box_min_, box_max_;  // the domain
  float cell_size_;          // radius + skin
  float reach_;              // cell_size_ with the 1e-4 margin: how far from a particle a row can matter
  Vec3f min_;                // the cells' origin: the particles' bounding box at the last build
  Vec3f inv_;                // cells per metre along each axis
  std::array<int, 3> n_;
  float skin_;
  int split_x_;
  // The time each layer's visit took in the last pass (layers_of's work; kept across builds while the
  // number of layers stays, as a step moves few particles to another layer), and the times of the pass
  // under way: written a layer per thread, and swapped in once the pass is done.
  mutable std::vector<double> layer_seconds_, timing_seconds_;
  mutable std::vector<int> visits_done_;  // for_each_layer_apart: per layer, visits done
  long builds_ = 0;
  std::uint64_t generation_ = 0;
  bool just_built_ = false;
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
