#pragma once
// LayerSchedule: the order and threads in which a pair loop visits the grid's cells, so that each pair is
// met once, no two threads write the same particle at once, and every particle's sums are added in the same
// order for any thread count. It visits whole layers of cells along z: a pass that meets each pair from the
// earlier of its two cells (UniformGrid::for_each_forward_range) writes only to the layer it visits and
// the next. Two schedules: alternating parities with a barrier between them (for_each_layer), and every
// layer apart, its writes to the next layer kept in sums of its own (for_each_layer_apart).
//
// A schedule keeps the time each layer's visit took in its last pass, to split the next pass's layers
// between the threads by work; a pair pass keeps one of its own (a model member), since passes differ in
// cost per layer.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include <omp.h>

#include "grid/uniform_grid.h"

namespace forcelab {

class LayerSchedule {
 public:
  // A first or last of for_each_layer that does nothing.
  struct NoRange {
    void operator()(std::uint32_t, std::uint32_t) const {}
  };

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
  // (a visit that loads past its ranges, as block_pass's blocks do, may).
  template <class Visit, class First = NoRange, class Last = NoRange>
  void for_each_cell_in_layers(const UniformGrid& grid, Visit&& visit, First&& first = {}, Last&& last = {}) {
    for_each_layer(
        grid,
        [&](int z, std::uint32_t, std::uint32_t) {
          grid.for_each_cell_of_layer(z, [&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
            if constexpr (std::is_invocable_v<Visit&, std::uint32_t, std::uint32_t, std::uint32_t, int>)
              visit(c, begin, end, z);
            else
              visit(c, begin, end);
          });
        },
        first, last);
  }

  // The same order and threads, a layer at a time: visit(z, begin, end) for every layer z of cells, whose
  // particles are [begin, end), for a pass that needs the layers but not their cells; first and last as
  // above. Each visit is timed, and the next pass over these layers splits them by those times
  // (layers_of). An even layer's visit clears its own layer and the odd one above, which no visit has
  // written yet; after the barrier an odd layer's visit finishes its own layer and the even one above,
  // which no visit writes any more, and the thread that visits layer 1 finishes layer 0 first. On a grid
  // periodic along z (an even number of layers) the last layer's forward ranges go round to layer 0: its
  // visit, the last odd one, finishes layer 0 after its own.
  template <class Visit, class First = NoRange, class Last = NoRange>
  void for_each_layer(const UniformGrid& grid, Visit&& visit, First&& first = {}, Last&& last = {}) {
    const int nz = grid.dims()[2], threads = omp_get_max_threads();
    const bool wraps = grid.periodic().axes[2];  // the last layer's visit writes to layer 0 too
    auto begin_of = [&](int z) { return grid.layer_begin(z); };
    // On a rank's grid, the layers of its ghosts above are not visited (their terms are their owner's).
    const Halo* halo = grid.halo();
    if (layer_seconds_.size() != std::size_t(nz)) layer_seconds_.clear();  // other layers: estimate
    timing_seconds_.assign(std::size_t(nz), 0.0);
    std::vector<Run> runs(2 * std::size_t(threads));
    for (int parity = 0; parity < 2; ++parity)
      for (int t = 0; t < threads; ++t)
        runs[std::size_t(parity * threads + t)].set(layers_of(grid, parity, 2, t, threads), 2);
#pragma omp parallel num_threads(threads)
    {
      const int thread = omp_get_thread_num();
      for (int parity = 0; parity < 2; ++parity) {
        auto visit_layer = [&](int z) {
          const double start = omp_get_wtime();
          const std::uint32_t below = begin_of(z), here = begin_of(z + 1),
                              above = begin_of(std::min(z + 2, nz));
          if (parity == 0) first(below, above);
          if (z == 1 && !wraps) last(begin_of(0), begin_of(1));
          if (!halo || halo->visits(z)) visit(z, below, here);
          if (parity == 1) last(below, above);
          if (parity == 1 && wraps && z == nz - 1) last(begin_of(0), begin_of(1));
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

  // Every layer z of cells once, visit(z, begin, end, next_begin, next_end), the particles of layer z being
  // [begin, end) and those of the layer after it [next_begin, next_end) (layer z + 1; layer 0 after the last
  // on a grid periodic along z; empty after the last on another), with no two layers' visits ordered: for a
  // pair loop whose visit of layer z writes to the particles of layer z and to sums of its own for those of
  // the next, which no other visit writes. last(begin, end) is called on each layer's particles once the
  // visits of that layer and the one before it are done, by the thread that did the later of the two. Each
  // thread takes one contiguous run of the layers holding about its share of their work (layers_of), walks it
  // front to back (a layer's particles are still in cache from the visit of the one below), and then takes
  // the layers still left of another's run from that run's end (Run). Which thread visits a layer changes no
  // result. Each visit is timed, as for for_each_layer.
  template <class Visit, class Last = NoRange>
  void for_each_layer_apart(const UniformGrid& grid, Visit&& visit, Last&& last = {}) {
    const int nz = grid.dims()[2], threads = omp_get_max_threads();
    const bool wraps = grid.periodic().axes[2];
    auto begin_of = [&](int z) { return grid.layer_begin(z); };
    const Halo* halo = grid.halo();  // as for for_each_layer
    if (layer_seconds_.size() != std::size_t(nz)) layer_seconds_.clear();
    timing_seconds_.assign(std::size_t(nz), 0.0);
    visits_done_.assign(std::size_t(nz), 0);
    std::vector<Run> runs(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) runs[std::size_t(t)].set(layers_of(grid, 0, 1, t, threads), 1);
#pragma omp parallel num_threads(threads)
    {
      const int thread = omp_get_thread_num();
      auto visit_layer = [&](int z) {
        const double start = omp_get_wtime();
        const int next = z + 1 < nz ? z + 1 : wraps ? 0 : nz;
        if (!halo || halo->visits(z))
          visit(z, begin_of(z), begin_of(z + 1), begin_of(next), begin_of(next + 1));
        // Layer k needs the visits of the layer before it and its own; the later one's thread finishes it
        // (acq_rel: it then sees the other visit's sums).
        for (int k : {z, next})
          if (k < nz &&
              std::atomic_ref<int>(visits_done_[std::size_t(k)]).fetch_add(1, std::memory_order_acq_rel) +
                      1 ==
                  (k == 0 && !wraps ? 1 : 2))
            last(begin_of(k), begin_of(k + 1));
        timing_seconds_[std::size_t(z)] = omp_get_wtime() - start;
      };
      for (int z; runs[std::size_t(thread)].take(true, z);) visit_layer(z);
      for (int other = 1; other < threads; ++other)
        for (int z; runs[std::size_t((thread + other) % threads)].take(false, z);) visit_layer(z);
    }
    layer_seconds_.swap(timing_seconds_);
  }

 private:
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
  std::pair<int, int> layers_of(const UniformGrid& grid, int z_first, int stride, int thread,
                                int threads) const {
    auto count = [&](int z) -> double {
      if (z >= grid.dims()[2]) return 0.0;
      return grid.layer_begin(z + 1) - grid.layer_begin(z);
    };
    const bool timed = layer_seconds_.size() == std::size_t(grid.dims()[2]);
    auto work = [&](int z) {
      return timed ? layer_seconds_[std::size_t(z)] : count(z) * (count(z) + 2.0 * count(z + 1));
    };
    double total = 0.0;
    for (int z = z_first; z < grid.dims()[2]; z += stride) total += work(z);
    const double lo = total * thread / threads, hi = total * (thread + 1) / threads;
    // Layer z goes to the thread whose [lo, hi) holds the middle of its work, the last thread taking what
    // lies at the very end: contiguous runs, every layer in exactly one.
    int z0 = 0, z1 = 0;
    double before = 0.0;
    for (int z = z_first; z < grid.dims()[2]; z += stride) {
      const double w = work(z), middle = before + 0.5 * w;
      if (middle >= lo && (middle < hi || thread == threads - 1)) {
        if (z1 == 0) z0 = z;
        z1 = z + stride;
      }
      before += w;
    }
    return {z0, z1};
  }

  // The time each layer's visit took in the last pass (layers_of's work; kept across builds while the
  // number of layers stays, as a step moves few particles to another layer), and the times of the pass
  // under way: written a layer per thread, and swapped in once the pass is done.
  std::vector<double> layer_seconds_, timing_seconds_;
  std::vector<int> visits_done_;  // for_each_layer_apart: per layer, visits done
};

}  // namespace forcelab
