#pragma once
// Stability maps: where each model x integrator pair goes unstable, measured against theory.
//
// A run advances a small scene for a fixed simulated time with the run guard's dt limit off (its
// finiteness check stays on) and is classified:
//   blowup  a position or velocity stopped being finite;
//   growth  the energy grew beyond a bound: the largest kinetic energy of the run is more than
//           kEscapeBound (or the model's ModelTesting::stability_escape_bound) times that of a reference run
//           (leapfrog at an eighth of the predicted step), or the largest of its last quarter more than
//           kGrowthBound times both that of its first quarter and that of the reference run's last quarter
//           (so that a scene whose energy rises as it should, settling or falling, is not taken for
//           growth: the reference rises alike);
//   stable  neither.
// A run stops as soon as its energy has passed the escape bound: the outcome is then decided. It takes at
// least kLeastSteps steps, as many as a default run at the prediction, so that above the prediction it
// still runs long enough for a slow instability to grow (wcsph on the seed scene had passed as stable at
// 30 times its estimate in the 13 steps of its 400 estimated ones; with 100 at least, at 5 times; with
// 400, at 1.3 times).
//
// The critical dt is the smallest dt at which runs turn unstable, found in two phases from the model's own
// estimate (ForceModel::stable_dt of the scene's first state): the bracket doubles dt from the estimate
// while runs stay stable (or halves it while they do not), then bisection in log dt narrows the bracket to
// a factor of 1 + kCriticalTolerance. Each run of the bracket steps by 2 only, so a run just above the
// limit is always tried: above its limit a run can blow apart early and then coast, its energy bounded,
// which the escape bound catches near the limit but not far beyond it.
//
// Each model says which scene, stiffnesses, duration and theory its map uses (ModelTesting); by default
// its own test scene, its stiffness parameter's default, 400 predicted steps, and as the prediction its own
// stable_dt of the scene's first state. spring_mass maps the pair oscillator against the theory of a
// linear spring (2/w for the symplectic schemes, 2.83/w for RK4; explicit Euler's energy grows at every dt,
// so its prediction is where the growth bound is passed); sph the resting block against the CFL step.
//
// A StabilitySetup can instead name any scene (the seed's, say): its runs then last 400 of the model's
// estimated steps, and the prediction is that estimate.
#include <string>
#include <vector>

#include "core/registry.h"

namespace forcelab {

// The bisection stops when the bracket is narrower than a factor of 1 + this: the measured critical dt (the
// bracket's geometric mean) is then within 1% of the limit.
constexpr double kCriticalTolerance = 0.02;
// The fewest steps of a stability run.
constexpr long kLeastSteps = 400;

enum class Outcome { stable, growth, blowup };
const char* outcome_name(Outcome o);

// Where a model's stability runs are made.
struct StabilitySetup {
  std::string scenes_dir = "scenes/validation";  // the models' stability scenes
  std::string scene;  // a scene file to run instead of the model's stability scene; empty: the model's
  std::vector<std::string> overrides;  // KEY=VALUE for `scene`, as forcelab run --set
  // The runs' simulated time, as a fraction of the model's (ModelTesting::stability_duration). Shorter runs
  // cost less; the critical dt of the symplectic schemes and RK4 does not depend on it once a run spans the
  // instability's growth (docs/validation.md), explicit Euler's does (its energy grows at every dt).
  double duration_factor = 1.0;
};

struct StabilityPoint {
  std::string model, integrator;
  double stiffness, dt;
  Outcome outcome;
  double energy_ratio;  // the run's largest kinetic energy over the reference run's (NaN for a blowup)
  double late_growth;   // its last quarter's largest kinetic energy over the larger of its first quarter's
                        // and the reference run's last quarter's (NaN: stopped at the escape bound)
};

// The reference run's largest kinetic energy, over the whole run and over its last quarter.
struct ReferenceEnergy {
  double all, last;
};

struct CriticalDt {
  std::string model, integrator;
  double stiffness;
  double measured;   // s; 0 when every dt tried was unstable (down to `lowest`)
  double lowest;     // the smallest dt tried
  double predicted;  // s
  std::string theory;
  double estimate;  // s: the model's own stable_dt for the scene's first state (ForceModel::stable_dt)
  double duration;  // s: the simulated time of each run
};

// One classified run of a model's stability scene at this stiffness and dt, against the reference run's
// largest kinetic energy.
StabilityPoint stability_run(const std::string& model, const std::string& integrator, double stiffness,
                             double dt, const ReferenceEnergy& reference, const StabilitySetup& setup,
                             const Registry& registry);

// The reference run's largest kinetic energies: leapfrog at an eighth of the model's predicted step, for
// as long as the integrator's runs last.
ReferenceEnergy reference_energy(const std::string& model, double stiffness, const StabilitySetup& setup,
                                 const Registry& registry, const std::string& integrator = "leapfrog");

// The theoretical critical dt of a pair at a stiffness (0: none is stable) and what it is.
CriticalDt predicted_critical(const std::string& model, const std::string& integrator, double stiffness,
                              const StabilitySetup& setup, const Registry& registry);

// The bracket from the model's estimate, then bisection to kCriticalTolerance (see above); each classified
// run is appended to `map`.
CriticalDt find_critical(const std::string& model, const std::string& integrator, double stiffness,
                         const ReferenceEnergy& reference, const StabilitySetup& setup,
                         const Registry& registry, std::vector<StabilityPoint>& map);

// One model at one stiffness: its reference run, then each integrator's critical dt (find_critical) and,
// with `grid`, runs at the predicted step times 2^-3 ... 2^3 that the search did not make, for the map.
struct StabilityStudy {
  std::vector<StabilityPoint> map;
  std::vector<CriticalDt> critical;  // in the order of `integrators`
};
StabilityStudy stability_study(const std::string& model, double stiffness,
                               const std::vector<std::string>& integrators, const StabilitySetup& setup,
                               const Registry& registry, bool grid = true);

// The stiffnesses a model is mapped over (its stiffness parameter's values; {0} for a model without one).
std::vector<double> stability_stiffnesses(const std::string& model, const Registry& registry);

}  // namespace forcelab
