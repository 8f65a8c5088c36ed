#pragma once
// What the tools know of a model beyond its parameters: `forcelab check` (validation/conformance.h), the
// stability map (validation/stability.h), the sweep (validation/sweep.h) and the benchmarks read it from
// the model's registry entry, so that none of them names a model. Every field but `scene` may be left
// unset; a model then still gets its check, its speed and a stability map from its own scene.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/parameters.h"

namespace forcelab {

// A test scene (ModelTesting::scene): one block of count^3 cells of the lattice ("cubic" or "fcc", README
// "Scene format") with this cell edge [m], jittered by `jitter` spacings, free in zero gravity with no
// walls, in a box with 4 cells of room on every side; 100 steps of dt [s].
std::string free_block_scene(int count, double spacing, const std::string& lattice, double jitter, double dt);

// The stability map's bounds on energy growth (validation/stability.h).
constexpr double kGrowthBound = 1.5, kEscapeBound = 100.0;

// A critical time step from theory [s], and the formula it came from.
struct StabilityTheory {
  double dt;
  std::string text;
};

struct ModelTesting {
  explicit ModelTesting(std::string test_scene = {}) : scene(std::move(test_scene)) {}

  // A small scene of the model (TOML, README "Scene format", without [simulation] model): a few hundred
  // particles at the model's natural spacing. `forcelab check` jitters its blocks into the test state; the
  // stability map runs it where stability_scene is empty.
  std::string scene;
  // The parameter that sets the model's stiffness (the stability map's axis and the sweep's stiffness
  // column), and the values the map runs (none: the parameter's default only).
  std::string stiffness;
  std::vector<double> stability_stiffnesses;
  // The parameters that are lengths scaling with the particle spacing, for the sweep's refinements (the
  // particle mass scales with the spacing's cube).
  std::vector<std::string> lengths;
  // The parameters that scale as 1 / length (a Morse potential's a), divided by the spacing's factor.
  std::vector<std::string> inverse_lengths;
  // The stability map's scene where it is not `scene`: a validation scene's name, with these overrides at
  // a stiffness (the stiffness itself is set too).
  std::string stability_scene;
  std::function<std::vector<std::string>(double stiffness)> stability_overrides;
  // The simulated time of a stability run [s], from the model's parameters at that stiffness, for an
  // integrator. Unset: 400 of the predicted critical steps.
  std::function<double(const ParamValues&, const std::string& integrator)> stability_duration;
  // The stability map's bound on a run's largest kinetic energy, in the reference run's (a smaller one for a
  // scene that barely moves when it is stable, so that a run that blows apart and coasts is caught).
  double stability_escape_bound = kEscapeBound;
  // The critical dt that theory predicts for an integrator on the stability scene (duration: the run's).
  // Unset: the model's own stable_dt of the scene's first state.
  std::function<StabilityTheory(const ParamValues&, const std::string& integrator, double duration)> theory;
  // Scene overrides that take away a piece of work this model can skip (the skip benchmarks).
  std::vector<std::string> skips;
};

}  // namespace forcelab
