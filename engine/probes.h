#pragma once
// Probes (a scene's [[probe]] tables, Scene::probes): what a run measures at fixed places, from the model's
// interpolation of its fields (ForceModel::sample), as `forcelab run --probes` writes them and the Python
// module returns them.
//
// A point probe gives the fluid's pressure [Pa], density [kg/m^3], velocity [m/s] and fraction (1 inside
// the fluid, 0 outside) at its point. A height probe gives the height [m] of the water standing on its
// floor on its vertical line, as a gauge in the water reads it: going up from the floor, the first point
// where the fluid fraction falls below 1/2 (spray above a gap does not count), found from samples a
// quarter of the interaction radius apart, the first a quarter radius above the floor (at the floor's
// face half the kernel lies in the wall), and linear interpolation between the two that bracket 1/2; 0
// where the first sample is below 1/2, the domain's top where it never falls below.
#include <string>
#include <vector>

#include "core/csv_io.h"
#include "core/scene.h"
#include "engine/simulation.h"

namespace forcelab {

// The values' names, in order: "<name>.pressure", "<name>.density", "<name>.vx", "<name>.vy", "<name>.vz",
// "<name>.fraction" for a point probe, "<name>.height" for a height probe.
std::vector<std::string> probe_columns(const std::vector<Probe>& probes);
// The values at the simulation's current state, in probe_columns' order.
std::vector<double> measure_probes(Simulation& sim, const std::vector<Probe>& probes);
// Throws InputError (one line) when there are probes and the model offers no interpolation (evaluating
// the simulation's state to find out, an evaluation its next step reuses).
void require_probes(Simulation& sim, const std::vector<Probe>& probes);

// Writes a row of probe values per call (forcelab run --probes): step,time, then probe_columns.
class ProbeWriter {
 public:
  ProbeWriter(const std::string& path, const std::vector<Probe>& probes);
  void write(long step, double time, const std::vector<double>& values);

 private:
  std::string path_;
  OutputFile file_;
};

}  // namespace forcelab
