#pragma once
// VTK output for seeing a run: one XML PolyData file (.vtp, binary appended) per frame, each particle a
// vertex with its velocity, density, pressure, id and kind (0 fluid, 1 boundary; in id order, density and
// pressure 0 for a model without them), and a ParaView collection (run.pvd) that lists the frames with their
// times. The collection is rewritten after every frame, so a run that stops early still leaves a readable
// series.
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
  std::size_t frames() const { return times_.size(); }

 private:
  std::string dir_;
  std::vector<double> times_;
};

}  // namespace forcelab
