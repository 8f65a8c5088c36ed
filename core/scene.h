#pragma once
// Scene: everything a run needs, read from TOML once and validated (units are SI; every key is documented in
// the README's "Scene format"). Tables: [simulation], [domain], [walls], [[block]], and one table per model
// or integrator named after it ([sph], [spring_mass]) holding that entry's parameters, and [grid].
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/external.h"
#include "core/parameters.h"
#include "core/particle_set.h"
#include "core/registry.h"

namespace forcelab {

using Vec3d = std::array<double, 3>;

// A lattice of count[0] x count[1] x count[2] cells of edge `spacing`, all with one velocity. A simple cubic
// lattice has a particle at min + (i + 1/2 + u) spacing in each cell; a face-centred cubic one (the
// closest packing, the rest state of an attractive pair potential) four, at min + (i + 1/4 + f + u)
// spacing with f = (0,0,0), (1/2,1/2,0), (1/2,0,1/2), (0,1/2,1/2). u is uniform in [-jitter, jitter] on each
// axis (0 by default: an exact lattice).
enum class Lattice { kCubic, kFcc };
struct Block {
  Vec3d min{};
  std::array<long, 3> count{};
  double spacing = 0.0;
  Vec3d velocity{};
  double jitter = 0.0;  // in spacings, [0, 0.5]
  Lattice lattice = Lattice::kCubic;
  Kind kind = Kind::kFluid;  // a boundary block stays at rest (velocity 0)
  long per_cell() const { return lattice == Lattice::kFcc ? 4 : 1; }
  long particles() const { return count[0] * count[1] * count[2] * per_cell(); }
};

// A probe ([[probe]]): where a run measures the model's fields (engine/probes.h). A point probe gives the
// pressure, density and velocity at `at`, interpolated from the fluid particles with the model's own
// kernel; a height probe gives the free surface's height above `floor` on the vertical line through
// at[0], at[1].
struct Probe {
  enum class Kind { kPoint, kHeight };
  std::string name;
  Kind kind = Kind::kPoint;
  Vec3d at{};
  double floor = 0.0;  // m, height probes: what the height is measured from
};

struct Scene {
  std::string source;  // the file it came from, for messages
  // What it was read from: the file's text and the overrides applied to it (for a checkpoint to read it
  // again as it was).
  std::string text;
  std::vector<std::string> overrides;
  std::string model;
  std::string integrator;
  double dt = 0.0;       // s; unused with auto_dt
  bool auto_dt = false;  // dt = "auto": each step dt_safety times the model's stable step for the state
  double dt_safety = 0.5;
  long steps = 0;
  // simulation.time: the simulated time at which the run ends [s], whichever of it and the steps comes first
  // (the last step is shortened to end on it); unset: the steps alone.
  std::optional<double> end_time;
  Vec3d domain_min{}, domain_max{};  // m
  Vec3d gravity{};                   // m/s^2
  // domain.periodic: the axes along which the domain wraps (a particle leaving at one face comes back at the
  // other, and pairs across the face interact).
  std::array<bool, 3> periodic{};
  // walls.enabled, per axis: penalty walls on the two faces across it (never on a periodic axis).
  std::array<bool, 3> walls{true, true, true};
  double wall_stiffness = 0.0;  // 1/s^2
  double wall_damping = 0.0;    // 1/s
  bool wall_particles = false;  // walls.particles: the walls also count in the model's density and pressure
  // kinds.boundary_mass: the mass of a boundary particle [kg]; unset: the model's particle mass.
  std::optional<double> boundary_mass;
  // The grid's Verlet skin, as a fraction of the model's interaction radius; unset: the model's own
  // (ForceModel::default_skin).
  std::optional<double> skin;
  // The [[block]] tables, then each [[box]] as the blocks of boundary particles that make it up (a solid box
  // one, a hollow one a slab per closed face); block_origin[k] names the table block k came from
  // ("block.0", "box.1"), for messages.
  std::vector<Block> blocks;
  std::vector<std::string> block_origin;
  std::vector<Probe> probes;
  ParamValues model_parameters;       // the selected model's, defaults filled in
  ParamValues integrator_parameters;  // the selected integrator's
};

// Reads and validates a scene. Each override is "dotted.key=TOML value" (e.g. "sph.gas_stiffness=3",
// "domain.gravity=[0,0,0]", "block.0.spacing=0.01"); a value that is not TOML is taken as a string.
// Throws InputError naming the file, key and value.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides,
                 const Registry& registry);
Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides, const Registry& registry);

// The particles of the scene's blocks, ids in block order. Throws InputError if there are none, or if a run
// of that many would not fit in the machine's memory (run_memory_estimate against machine_memory), before
// allocating them.
ParticleSet make_particles(const Scene& scene);
long scene_particles(const Scene& scene);
// Bytes a run of this many particles takes at its peak, rounded up from the largest peak measured: 186 B per
// particle, spring_mass with rk4 on the seed scene (524,288 particles; forcelab run's "peak memory"; sph
// with leapfrog 101 B). A --dump keeps a copy of the state on top.
constexpr double kRunBytesPerParticle = 200.0;
double run_memory_estimate(long particles);
// The machine's physical memory in bytes.
double machine_memory();

External external_of(const Scene& scene);

// The name in `candidates` closest to `name` by edit distance ("" when there are none).
std::string nearest_name(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace forcelab
