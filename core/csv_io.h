#pragma once
// CSV in and out: initial states (--init), per-step diagnostics (--diagnostics) and final states (--dump).
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/diagnostics.h"
#include "core/particle_set.h"

namespace forcelab {

// A file open for writing, closed when it goes out of scope.
using OutputFile = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

// Opens path for writing; throws InputError naming it when it cannot.
OutputFile open_output(const std::string& path);

// Creates the folder dir (and its parents) if it does not exist; throws InputError naming it when it cannot.
void create_output_folder(const std::string& dir);

// Particles from a CSV with header "x,y,z" or "x,y,z,vx,vy,vz" (m, m/s). Throws InputError naming the file
// and line on a missing file, a wrong header, a short row or a value that is not a finite number.
ParticleSet read_particles_csv(const std::string& path);
// The same from rows x, y, z, vx, vy, vz (from Python), checked alike: finite, within float's range, at
// least one; source names them in a message.
ParticleSet particles_from_rows(const std::vector<std::array<double, 6>>& rows, const std::string& source);

// One row per particle in id order: id,x,y,z,vx,vy,vz,ax,ay,az,density,pressure (0 where the model has
// none),kind (0 fluid, 1 boundary: Kind).
void write_state_csv(const std::string& path, const ParticleSet& p);
// Throws NumericalError naming the file and the particle if any position, velocity, acceleration, density
// or pressure is not finite: what every writer of particles calls first, so no file holds a NaN.
void require_finite(const ParticleSet& p, const std::string& path);

// The columns of kDiagnosticsColumns (core/diagnostics.h): step,time,dt,kinetic_energy,momentum_x,
// momentum_y,momentum_z,max_speed,min_density,mean_density,max_density (dt: the step that led to the row; 0
// on the initial row)
class DiagnosticsWriter {
 public:
  explicit DiagnosticsWriter(const std::string& path);
  void write(long step, double time, double dt, const Diagnostics& d);

 private:
  std::string path_;
  OutputFile file_;
};

}  // namespace forcelab
