#pragma once
// ForceModel: the interface every force model implements. It is called once per evaluation (a virtual call
// per step or stage, never per pair); compute() runs the model's pair kernels on the engine's passes, which
// are compiled once per SIMD target (engine/model.h).
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "core/external.h"
#include "core/finish.h"
#include "core/particle_set.h"
#include "core/profile.h"
#include "core/state_scan.h"

namespace forcelab {

class UniformGrid;  // grid/uniform_grid.h, a layer above

// The fluid's fields at a point, interpolated from the fluid particles j near it with the model's own
// kernel W and each particle's volume V_j = M / rho_j: fraction = sum_j V_j W(x - x_j), and each field
// f = sum_j f_j V_j W(x - x_j) / fraction (Shepard's normalisation; all 0 where fraction is 0).
struct FieldSample {
  double fraction = 0.0;  // 1 inside the fluid, falling to 0 across its surface
  double density = 0.0;   // kg/m^3
  double pressure = 0.0;  // Pa
  std::array<double, 3> velocity{};
};

class ForceModel {
 public:
  virtual ~ForceModel() = default;

  virtual std::string_view name() const = 0;
  // Mass of every particle [kg] (all particles are alike, as in the seed).
  virtual double particle_mass() const = 0;
  // Distance beyond which two particles do not interact [m]; 0 means the model needs no grid.
  virtual float interaction_radius() const = 0;
  // Grid layout: cells along x are 1/split of the interaction radius (see UniformGrid). Chosen by
  // measurement: shorter rows pay for a vectorised pair loop, not for a scalar one.
  virtual int grid_split_x() const { return 1; }
  // The grid's Verlet skin, as a fraction of interaction_radius(), for a scene that sets none (grid.skin):
  // the one this model's passes were measured fastest with.
  virtual float default_skin() const { return 0.0f; }
  // Whether the model takes particles of this kind. Every model takes fluid; one that takes boundary
  // particles says what their pairs with fluid do: as particles that do not move (sph, spring_mass), or
  // otherwise, its kernels reading the kind column (ParticleSet::kinds()) as an input. Simulation refuses a
  // set with a kind its model does not take.
  virtual bool supports(Kind k) const { return k == Kind::kFluid; }
  // Probes (engine/probes.h): the fields at x, from the state the grid was built from and the last
  // evaluation's columns; nullopt for a model that offers no interpolation (a scene with probes is then
  // refused).
  virtual std::optional<FieldSample> sample(const ParticleSet&, const UniformGrid&,
                                            const Vec3f& /*x*/) const {
    return std::nullopt;
  }
  // The integrated columns (ParticleSet::integrated()) whose total over the particles the model's exact
  // dynamics conserve: `forcelab check` verifies that their rates sum to zero (the total mass, for a
  // continuity equation whose terms are equal and opposite).
  virtual std::vector<std::string> conserved() const { return {}; }
  // Registers the model's extra columns (density, pressure, ...) on the particle set, and its integrated
  // state (ParticleSet::add_integrated), whose initial values it sets where the columns are new (after
  // attach_walls, so from the scene's gravity where it likes).
  virtual void attach(ParticleSet&) {}
  // The scene's external accelerations, for a model whose terms depend on the walls (walls.particles:
  // the box's walls count as boundary particles) or on boundary particles' own mass (e.boundary_mass). A
  // model that has no such terms refuses walls.particles, and a boundary mass other than particle_mass().
  virtual void attach_walls(const External& e);
  // Overwrites ax, ay, az with the model's acceleration at the current positions and velocities, and calls
  // finish on every particle once its acceleration is final (Finish). The grid was built from these
  // positions. Each pass is timed into the profile under "<model>.<pass>".
  virtual void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) = 0;
  // Once each step, after the integrator has advanced the state dt [s]: a correction to the positions
  // from the step's last evaluation (particle shifting), which leaves the accelerations as they are (the
  // next step starts from them, as it would without).
  virtual void after_step(ParticleSet&, double /*dt*/) {}
  // Largest time step [s] at which an explicit integrator stays stable, for a state with these extremes
  // (the estimate, with its safety factors; README "Stability").
  virtual double stable_dt(const StateBounds& b) const = 0;
  // Whether stable_dt reads b.max_acceleration (if not, the guard does not scan the acceleration).
  virtual bool stable_dt_needs_acceleration() const { return true; }
  // The potential energy [J] of the model's conservative forces at the state the grid was built from, for
  // a model whose exact dynamics never gain energy (its other forces only dissipate); nullopt for a model
  // without such an energy. The run guard watches the total for growth (Simulation).
  virtual std::optional<double> potential_energy(const ParticleSet&, const UniformGrid&) const {
    return std::nullopt;
  }
  // For `forcelab check`: the model's accelerations evaluated from the same pair terms over every pair, in
  // double precision with no grid and no SIMD (engine::reference_pass), in memory order, in the grid's
  // periodic box (UniformGrid::periodic; its cells unused); empty for a model that offers none.
  virtual std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet&,
                                                                     const UniformGrid&) const {
    return {};
  }
  // What the model keeps between evaluations that its results depend on (a contact list met in its own
  // order), for a checkpoint to resume the same bits; the grid as saved and loaded with it. A model that
  // keeps only scratch, recomputed by every evaluation, saves nothing. On a rank of a distributed run (the
  // grid has a halo) it is rank 0's save that is written, and it must be one a single process can load
  // whole: nothing in this rank's indices (PairList saves an empty list there, which the next evaluation
  // lists again with the same bits).
  virtual void save_state(StateWriter&, const UniformGrid&) const {}
  virtual void load_state(StateReader&, const UniformGrid&) {}
  // The same for a state: one pass to find its extremes.
  double max_stable_dt(const ParticleSet& p) const {
    return stable_dt(scan_state(p, stable_dt_needs_acceleration()).bounds);
  }
};

inline void ForceModel::attach_walls(const External& e) {
  if (e.wall_particles)
    throw InputError("walls.particles: model " + std::string(name()) +
                     " has no boundary particles (sph has)");
  if (e.boundary_mass > 0.0 && float(e.boundary_mass) != float(particle_mass()))  // the passes' precision
    throw InputError("kinds.boundary_mass: model " + std::string(name()) +
                     " has one mass for every particle, its particle_mass (sph weighs each by its own)");
}

}  // namespace forcelab
