#pragma once
// PairList: a Verlet list for a pair pass whose kernel is met by few of its candidates (a contact law):
// per layer of grid cells, each particle's candidates within the cutoff plus a margin, in the order the
// grid's forward ranges meet them. A pass over the ranges writes the list on the way; while it holds, the
// next passes read their candidates from it instead of walking the ranges, and meet the same pairs in the
// same order, so the results are the same bits either way.
//
// The list holds while the grid has not been rebuilt since (the same generation: the cells still hold, so a
// pair in cells that are not adjacent is not within the cutoff) and no particle has moved margin/2 since:
// a pair of adjacent cells left out was at least cutoff + margin apart then, so it is still at least the
// cutoff apart. For a list made where its grid was just built, on cells with a skin of at most the margin,
// the grid's own check is that test (it keeps the cells only while no particle has moved skin/2), so the
// list then keeps no positions of its own.
#include <cstdint>
#include <vector>

#include "core/particle_set.h"
#include "engine/layer_schedule.h"
#include "grid/uniform_grid.h"

namespace forcelab {

class PairList {
 public:
  // Where a pass takes each particle's candidates from: the grid's ranges, the ranges while listing those
  // within the cutoff plus the margin, or the list.
  enum class Source { kRanges, kRangesListed, kList };

  // margin: how much farther than the cutoff the list reaches [m].
  PairList(float cutoff, float margin) : cutoff_(cutoff), margin_(margin) {}

  // The source of this evaluation's pass, to call once per evaluation: the list while it holds; else the
  // ranges, listed on the way unless the last list was never read and the grid is fresh (in a flow that
  // rebuilds the grid at most steps a list seldom lasts to the next, and listing is not free).
  Source source(const ParticleSet& p, const UniformGrid& grid);
  // To call after a pass that listed (source() was kRangesListed).
  void listed(const ParticleSet& p, const UniformGrid& grid);

  float cutoff() const { return cutoff_; }

  // The list and what decides whether it holds (a checkpoint), for the grid as saved and loaded with it:
  // a generation is kept as whether it was the grid's.
  void save(StateWriter& w, const UniformGrid& grid) const;
  void load(StateReader& r, const UniformGrid& grid);
  float reach() const { return cutoff_ + margin_; }

  // Per layer of cells: per particle, its count of candidates and then their indices (the pass's).
  std::vector<std::vector<std::uint32_t>> layers;
  // Per output, the sums of each particle's pairs with the layer below its own (the pass's).
  std::vector<Column> below;
  LayerSchedule schedule;

 private:
  bool holds(const ParticleSet& p, const UniformGrid& grid) const;

  float cutoff_, margin_;
  std::vector<float> listed_x_, listed_y_, listed_z_;
  std::uint64_t listed_generation_ = 0;     // the grid's when listed, 0: no list
  bool listed_at_build_ = false;            // made where its grid was built, the skin <= the margin
  std::uint64_t evaluated_generation_ = 0;  // the grid's at the last evaluation
  long list_reads_ = -1;                    // passes that read the last list; -1: none made yet
};

}  // namespace forcelab
