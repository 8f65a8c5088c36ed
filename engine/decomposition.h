#pragma once
// Decomposition: a run split over the ranks of an mpirun (Simulation::distribute) in slabs of whole layers
// of cells along z, with the same bits as one process.
//
// Every sum's order is fixed by the cells: the layer schedule gives a particle of layer z its terms from
// the visits of layers z - 1 and z, in the order of their parities, and the grid orders a cell's particles
// by (kind, id). So each rank lays the one process's cells (the grid covers every rank's particles'
// bounding box, set_cover) and holds its slab [first, end) of layers and, as ghosts, copies of the layers
// first - 1 and end, which are at least the interaction radius plus the skin thick: it then visits its own
// particles' pairs in the one process's order. At each build of the grid (which every rank makes when one
// process would: some particle has moved too far), the slabs are cut again by particle count, the
// particles go to the ranks that own their layers, and each rank's lowest and highest layers to its
// neighbours as ghosts; between builds, every pair pass refreshes the ghosts' copy of the columns it reads
// (grid/halo.h). In memory each rank holds its ghost layer below, its own layers, its ghost layer above:
// its own particles are one range, and the ranks' ranges in rank order are the one process's memory.
//
// Along a periodic z the neighbours wrap: rank 0's ghosts below are the last layer, the last rank's ghosts
// above layer 0 (so rank 0's own particles are one range, its ghosts below after them in memory).
#include <cstdint>
#include <optional>
#include <vector>

#include "core/particle_set.h"
#include "grid/halo.h"
#include "grid/uniform_grid.h"

namespace forcelab {

class Decomposition {
 public:
  // Before a build of `grid` (every rank at once): the cover of every rank's own particles, the slabs cut
  // by their counts, and each particle sent to the rank that owns its layer and, from a slab's lowest or
  // highest layer, to the neighbour below or above as a ghost. The first call takes the whole set, the
  // same on every rank (each made it from the scene), and keeps its part of it.
  void redistribute(ParticleSet& p, UniformGrid& grid);
  // After that build: this rank's own range and its halo, set on the grid.
  void index(UniformGrid& grid);
  // For a state loaded whole on every rank (a checkpoint) whose grid is built: the slabs cut from its
  // layers, and this rank's window of them (its own layers and a ghost layer each side) kept, in order,
  // with the grid's cells over it, so that the run goes on without a build, as one process's would.
  void adopt(ParticleSet& p, UniformGrid& grid);

  // This rank's own particles: [begin, end) of its set (every particle before the first build).
  std::uint32_t own_begin() const { return own_begin_; }
  std::uint32_t own_end() const { return own_end_; }
  // On rank 0: every rank's own particles [begin, end) of p, with every column, in the one process's memory
  // order; elsewhere nullopt. Every rank calls it.
  static std::optional<ParticleSet> gather(const ParticleSet& p, std::uint32_t begin, std::uint32_t end);
  // The slabs: rank r's layers are [first_layer(r), first_layer(r + 1)).
  int first_layer(int rank) const { return bounds_[std::size_t(rank)]; }
  int owner_of_layer(int z) const { return owner_of_[std::size_t(z)]; }
  const Halo& halo() const { return halo_; }
  // This rank's particles sent to the rank that owns them now, and its ghost copies sent, over every build.
  std::uint64_t migrated() const { return migrated_; }
  std::uint64_t ghosts_sent() const { return ghosts_sent_; }
  // Seconds in redistribute's exchanges (the reductions and the rows sent, waiting for the others included).
  double exchange_seconds() const { return exchange_seconds_; }
  // Bytes of rows this rank has sent to other ranks at builds (the migrants and the ghosts' copies).
  std::uint64_t exchange_bytes() const { return exchange_bytes_; }

 private:
  bool whole_ = true;          // before the first build: every rank holds the whole set
  std::vector<int> bounds_;    // rank r's layers: [bounds_[r], bounds_[r + 1])
  std::vector<int> owner_of_;  // each layer's rank
  Halo halo_;
  std::uint32_t own_begin_ = 0, own_end_ = 0;
  std::uint64_t migrated_ = 0, ghosts_sent_ = 0;
  double exchange_seconds_ = 0.0;
  std::uint64_t exchange_bytes_ = 0;
};

}  // namespace forcelab
