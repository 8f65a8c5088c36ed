#pragma once
// Simulation: owns the particles, the grid, one force model and one integrator, and advances them.
//
//   step(dt):  [evaluate if the acceleration is stale]  then  integrator.advance(dt, evaluate)  then  guard
//   evaluate:  grid.update (may reorder the particles)  ->  model.compute, which finishes each particle once
//              its acceleration is final (Finish): the external accelerations, then the integrator's `then`
//
// The guard is one pass over the new state (scan_state): a non-finite position or velocity, or a dt more
// than guard_factor() times the model's stable step for that state, stops the run with a NumericalError
// naming the step, the time, the particle and what went wrong, and the dt that would have been stable.
//
// For a model with a potential energy (ForceModel::potential_energy), the guard also watches the total
// energy, every kEnergyEvery steps: the exact dynamics never gain energy, so a total more than
// energy_limit() times the energy in play at the start (kinetic plus the magnitude of each potential) above
// its initial value stops the run. This catches a scheme that gains energy while staying finite and slow,
// such as explicit Euler on springs. A symplectic scheme near its stability limit can trip it too: its
// measured energy then swings by more than its value, and its results are no better.
//
// Each phase is timed into profile(): "grid", the model's passes (the last of them includes the finishing:
// the external accelerations and the integrator's `then`), "integrate" (the integrator's own arithmetic
// outside the evaluations it calls).
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/external.h"
#include "core/force_model.h"
#include "core/integrator.h"
#include "core/particle_set.h"
#include "core/profile.h"
#include "core/registry.h"
#include "core/scene.h"
#include "core/state_scan.h"
#include "engine/decomposition.h"
#include "grid/uniform_grid.h"

namespace forcelab {

class Simulation {
 public:
  // The models' stable-step estimates are conservative: the stability map measures the critical steps of
  // the symplectic schemes at 1 to 3.3 times them (README "Stability"), so a dt somewhat above an estimate
  // is still stable, and one more than 3 times it is not trusted.
  static constexpr double kGuardFactor = 3.0;
  // The guard's limit on dt, in stable steps; infinity leaves only the finiteness check (for measuring
  // where a scheme really goes unstable: validation/stability.h).
  void set_guard_factor(double factor) { guard_factor_ = factor; }
  double guard_factor() const { return guard_factor_; }
  static constexpr double kEnergyLimit = 1.0;
  static constexpr long kEnergyEvery = 128;
  // The guard's limit on energy growth, in initial energies in play; infinity switches the energy check off.
  // Set before the first step.
  void set_energy_limit(double limit) { energy_limit_ = limit; }
  double energy_limit() const { return energy_limit_; }

  // skin: the grid's Verlet skin as a fraction of the model's interaction radius (0: rebuild once a
  // particle has left its cell; UniformGrid); none: the model's own (ForceModel::default_skin).
  Simulation(ParticleSet particles, std::unique_ptr<ForceModel> model, std::unique_ptr<Integrator> integrator,
             const External& external, std::optional<float> skin = std::nullopt);

  // Throws NumericalError when the guard trips; the state is then the failed one, last_good() the one
  // before (when kept).
  void step(double dt);
  // Keeps a copy of the state before each step (a copy per step: for writing the last good state out
  // when a run fails).
  void keep_last_good(bool keep);
  // The model's stable step for the current state (for dt = "auto"): from the guard's scan after a step,
  // from a scan of its own (after an evaluation, for the acceleration) before the first.
  double stable_dt();
  // The extremes the guard's scan found in the state the last step left (max_acceleration 0 for a model
  // whose stable step does not read it).
  const StateBounds& last_bounds() const { return last_bounds_; }
  const ParticleSet* last_good() const { return last_good_ ? &*last_good_ : nullptr; }
  // The same as one process holds it (gathered(), of the last good state).
  std::optional<ParticleSet> gathered_last_good() const;
  // Under mpirun with several ranks: splits the run over them (engine/decomposition.h), with the same bits
  // as one process: before the first step (every rank made the same simulation from the same scene), or
  // just after a load (every rank read the same checkpoint). Throws InputError for what it cannot split: a
  // model without an interaction radius (and, after a load, a periodic z). A distributed save() is rank 0's,
  // the one process's bytes but for a model's kept state, which is one the one process can load
  // (ForceModel::save_state).
  void distribute();
  bool distributed() const { return ranks_ != nullptr; }
  const Decomposition* decomposition() const { return ranks_.get(); }
  // Every particle, as one process holds it (in its memory order, every column): on rank 0 of a
  // distributed run, the ranks' own particles gathered (every rank calls it; elsewhere nullopt); else a copy.
  std::optional<ParticleSet> gathered() const;
  // This rank's own particles alone (a copy; all of them on one process).
  ParticleSet own_particles() const;
  // The particles in the run: every rank's (a distributed run's particles() are this rank's and its ghosts).
  std::size_t particle_count() const { return particle_count_; }
  // Fills the acceleration (and model columns such as density) at the current state.
  void evaluate();
  // Kinetic energy, the model's potential energy and that of the external accelerations [J], at the
  // current state (evaluating first if needed, for the grid); nullopt for a model without a potential.
  struct Energy {
    double kinetic, model, external;
    double total() const { return kinetic + model + external; }
  };
  std::optional<Energy> energy();
  // The model's fields at x (ForceModel::sample) at the current state, evaluating first if needed.
  std::optional<FieldSample> sample(const Vec3f& x);

  const ParticleSet& particles() const { return particles_; }
  const ForceModel& model() const { return *model_; }
  const Integrator& integrator() const { return *integrator_; }
  const Profile& profile() const { return profile_; }
  const UniformGrid& grid() const { return grid_; }
  const External& external() const { return external_; }
  double time() const { return time_; }
  long steps_done() const { return steps_; }

  // Everything the next steps depend on (a checkpoint): the particles in memory order with every column
  // (the integrator's stage states among them), the grid's cells, the model's kept state, the step, the
  // time, whether the acceleration is current, the guard's last bounds and initial energy. load() onto a
  // Simulation made for the same scene (the same model, integrator and parameters) continues as the saved
  // one would have, to the bit.
  void save(StateWriter& w) const;
  void load(StateReader& r);

 private:
  // before, then: the integrator's updates (Evaluate); scan: scan each particle for the guard as it is
  // finished, after `then` (scan_parts_).
  void evaluate_into(ParticleSet& p, const Finish& before, const Finish& then, bool scan);
  // s: the scan of the new state.
  void guard(double dt, const StateScan& s);
  // The run guard's failure at dt for the scan s of p, if any (guard throws it).
  std::optional<NumericalError> guard_failure(const ParticleSet& p, double dt, const StateScan& s) const;
  // A distributed run's guard: the own particles' scan over every rank; a failure said as one process would
  // (from the gathered state) on every rank.
  void guard_ranks(double dt, ScanPart own);
  // The own particles of a distributed run: [begin, end) of particles_ (all of them otherwise).
  std::pair<std::uint32_t, std::uint32_t> own() const;
  ScanPart own_scan(const ParticleSet& p) const;
  void guard_energy(double dt);
  // Evaluates if the acceleration is stale, and before the first step finds the state's bounds.
  void prepare();

  ParticleSet particles_;
  std::size_t particle_count_ = 0;
  std::unique_ptr<ForceModel> model_;
  std::unique_ptr<Integrator> integrator_;
  External external_;
  UniformGrid grid_;  // unused (empty) for a model with no interaction radius
  Profile profile_;
  std::unique_ptr<Decomposition> ranks_;  // a distributed run's
  bool ghosts_current_ = false;           // every column of the ghosts refreshed since the state changed
  std::optional<ParticleSet> last_good_;
  std::pair<std::uint32_t, std::uint32_t> last_good_own_;
  StateBounds last_bounds_;      // of the state before the step
  struct alignas(64) ScanSlot {  // a thread's part of the guard's scan, a cache line of its own
    ScanPart part;
  };
  std::vector<ScanSlot> scan_parts_;
  double guard_factor_ = kGuardFactor;
  double energy_limit_ = kEnergyLimit;
  std::optional<Energy> initial_energy_;  // for the energy check, from the first prepare()
  bool acceleration_current_ = false;
  double time_ = 0.0;
  long steps_ = 0;
};

// A scene's simulation, and its run.
Simulation make_simulation(const Scene& scene, const Registry& registry, ParticleSet particles);

// The dt of the simulation's next step: the scene's, or with dt = "auto" dt_safety times the model's
// stable step for the current state; shortened to end on the scene's end_time.
double next_dt(const Scene& scene, Simulation& sim);

// Whether the run is over: the scene's steps taken, or its end_time reached.
bool run_done(const Scene& scene, const Simulation& sim);

// The run loop of every tool (forcelab run and resume, the Python module, the validation cases): steps the
// simulation to the scene's end, each step's dt from next_dt, calling after_step(dt) after each; stops
// early where after_step returns false. A NumericalError of the run guard propagates.
template <class AfterStep>
void run_to_end(const Scene& scene, Simulation& sim, AfterStep&& after_step) {
  while (!run_done(scene, sim)) {
    const double dt = next_dt(scene, sim);
    sim.step(dt);
    if (!after_step(dt)) return;
  }
}

}  // namespace forcelab
