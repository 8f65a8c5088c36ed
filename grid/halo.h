#pragma once
// Halo: a rank's ghost layers, for a grid split over the ranks of an mpirun in slabs of whole layers of
// cells along z (engine/decomposition.h). The particles of a rank's lowest and highest layers are copied to
// the ranks below and above, which hold them, in the same order, as their ghost layers; refresh() brings
// those copies' values of some columns up to date. Every pair pass of the engine refreshes the columns it
// reads before it visits the cells, so a model needs no line of its own for it.
#include <cstdint>
#include <span>

namespace forcelab {

struct Halo {
  // One neighbour: its rank (-1: none), this rank's particles it takes copies of, and where its own copies
  // lie here.
  struct Side {
    int rank = -1;
    std::uint32_t send_begin = 0, send_end = 0, receive_begin = 0, receive_end = 0;
  };
  Side below, above;
  // The layers a pass visits on this rank: its own, [first_layer, end_layer), and the ghosts' below it
  // (ghost_below, -1 for none), whose visit adds to its lowest layer; a visit of any other (the ghosts above)
  // writes to nothing this rank owns, and the layer schedule skips it.
  int first_layer = 0, end_layer = 1 << 30, ghost_below = -1;
  bool visits(int z) const { return (z >= first_layer && z < end_layer) || z == ghost_below; }
  // This rank's own particles, [own_begin, own_end): what a decision over the particles is to read, and
  // then to reduce over the ranks.
  std::uint32_t own_begin = 0, own_end = 0;
  // Each column's values of this rank's copied particles sent, and the ghosts' received (every rank calls
  // it alike, with the same columns in the same order).
  void refresh(std::span<float* const> columns) const;
  // Bytes and messages this rank has sent through refresh, and the seconds refresh took (waiting for the
  // neighbours included), since it started.
  mutable std::uint64_t bytes_sent = 0, messages_sent = 0;
  mutable double seconds = 0.0;
};

}  // namespace forcelab
