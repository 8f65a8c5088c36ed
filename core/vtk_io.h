#pragma once
// VTK output for seeing a run: one XML PolyData file (.vtp, binary appended) per frame, each particle a
// vertex with its velocity, density, pressure, id and kind (0 fluid, 1 boundary; in id order, density and
// pressure 0 for a model without them), and a ParaView collection (run.pvd) that lists the frames with their
// times. The collection is rewritten after every frame, so a run that stops early still leaves a readable
// series. A distributed run writes each frame as one piece per rank and a .pvtp that lists them.
#include <string>
#include <vector>

#include "core/particle_set.h"

namespace forcelab {

class VtkWriter {
 public:
  // Creates the folder if needed. Throws InputError when it cannot.
  explicit VtkWriter(std::string dir);
  // Writes frame_<n>.vtp for the state at `time` and adds it to run.pvd.
  void write(const ParticleSet& p, double time);
  // On a rank of a distributed run (every rank calls it, `own` its own particles): its piece,
  // frame_<n>_p<rank>.vtp (its particles in id order), and on rank 0 frame_<n>.pvtp, which lists every
  // rank's piece, added to run.pvd. ParaView and VTK's XML PPolyData reader read the frame whole.
  void write_piece(const ParticleSet& own, double time, int rank, int ranks);
  std::size_t frames() const { return times_.size(); }

 private:
  void add_to_collection(double time, const std::string& frame);
  std::string dir_;
  std::vector<double> times_;
  std::vector<std::string> frames_;
};

}  // namespace forcelab
