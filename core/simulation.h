#pragma once
// Simulation: owns the particles, the grid, one force model and one integrator, and advances them.
//
//   step(dt):  [evaluate if the acceleration is stale]  then  integrator.advance(dt, evaluate)
//   evaluate:  grid.build (reorders the particles)  ->  model.compute  ->  external accelerations
//
// Each phase is timed into profile(): "grid", the model's passes, "external", "integrate" (the integrator's
// own arithmetic, without the evaluations it calls).
#include <memory>
#include <optional>

#include "core/external.h"
#include "core/force_model.h"
#include "core/integrator.h"
#include "core/particle_set.h"
#include "core/profile.h"
#include "grid/uniform_grid.h"

namespace forcelab {

class Simulation {
 public:
  // skin: the grid's Verlet skin as a fraction of the model's interaction radius (0: rebuild every
  // evaluation).
  Simulation(ParticleSet particles, std::unique_ptr<ForceModel> model, std::unique_ptr<Integrator> integrator,
             const External& external, float skin = 0.0f);

  void step(double dt);
  // Fills the acceleration (and model columns such as density) at the current state.
  void evaluate();

  const ParticleSet& particles() const { return particles_; }
  const ForceModel& model() const { return *model_; }
  const Integrator& integrator() const { return *integrator_; }
  const Profile& profile() const { return profile_; }
  const UniformGrid& grid() const { return grid_; }
  double time() const { return time_; }
  long steps_done() const { return steps_; }

 private:
  void evaluate_into(ParticleSet& p);

  ParticleSet particles_;
  std::unique_ptr<ForceModel> model_;
  std::unique_ptr<Integrator> integrator_;
  External external_;
  UniformGrid grid_;  // unused (empty) for a model with no interaction radius
  Profile profile_;
  bool acceleration_current_ = false;
  double time_ = 0.0;
  long steps_ = 0;
};

}  // namespace forcelab
