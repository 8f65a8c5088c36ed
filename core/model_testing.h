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

// One run of the work-precision sweep: a validation case's scene (scenes/validation/<case_name>.toml) run
// by `model` with `integrator`, its particle spacing times spacing_factor, these of the model's
// parameters set, and its dt times dt_factor times spacing_factor; or with auto_dt, dt = "auto" at
// dt_safety 0.5 times dt_factor for the scene's simulated time (its steps times its dt).
struct SweepRun {
  std::string case_name, model, integrator;
  double dt_factor = 1.0, spacing_factor = 1.0;
  std::vector<std::pair<std::string, double>> parameters;
  bool auto_dt = false;
  std::vector<std::string> scene;  // scene overrides (KEY=VALUE, as forcelab run --set), e.g. walls.particles
};

// Every combination of integrator x spacing factor x each parameter's values x dt factor, in that nesting.
std::vector<SweepRun> sweep_runs(const std::string& case_name, const std::string& model,
                                 const std::vector<std::string>& integrators,
                                 const std::vector<double>& dt_factors,
                                 const std::vector<double>& spacing_factors,
                                 const std::vector<std::pair<std::string, std::vector<double>>>& parameters,
                                 bool auto_dt = false, const std::vector<std::string>& scene = {});

// The stability map's bounds on energy growth (validation/stability.h).
constexpr double kGrowthBound = 1.5, kEscapeBound = 100.0;

// A critical time step from theory [s], and the formula it came from.
struct StabilityTheory {
  double dt;
  std::string text;
};

struct ModelTesting {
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
  // The model's runs of the validation cases (`full`: the larger sweep). Unset: it has no validation case.
  std::function<std::vector<SweepRun>(bool full)> sweep;
  // Scene overrides that take away a piece of work this model can skip (the skip benchmarks).
  std::vector<std::string> skips;
};

}  // namespace forcelab
