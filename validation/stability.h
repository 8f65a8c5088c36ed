#pragma once
// Stability maps: where each model x integrator pair goes unstable, measured against theory.
//
// A run advances a small standard scene for a fixed simulated time with the run guard's dt limit off (its
// finiteness check stays on) and is classified:
//   blowup  a position or velocity stopped being finite;
//   growth  the energy grew beyond a bound: the largest kinetic energy of the run is more than
//           kEscapeBound (or the model's ModelTesting::stability_escape_bound) times that of a reference run
//           (leapfrog at a 32nd of the predicted step), or the largest of its last quarter more than
//           kGrowthBound times that of its first quarter;
//   stable  neither.
// The critical dt is the smallest dt at which runs turn unstable: found by stepping up from a stable dt by
// factors of sqrt(2) to the first unstable one, then by bisection in log dt between the two. (Not by
// bisection over the whole range: above its limit a run can blow apart early and then coast, its energy
// bounded, and pass both bounds; sph at k_gas 96 m^2/s^2 did so at 2 to 3 times its critical dt.)
//
// Each model says which scene, stiffnesses, duration and theory its map uses (ModelTesting); by default
// its own test scene, its stiffness parameter's default, 400 predicted steps, and as the prediction its own
// stable_dt of the scene's first state. spring_mass maps the pair oscillator against the theory of a
// linear spring (2/w for the symplectic schemes, 2.83/w for RK4; explicit Euler's energy grows at every dt,
// so its prediction is where the growth bound is passed); sph the resting block against the CFL step.
#include <string>
#include <vector>

#include "core/registry.h"

namespace forcelab {

enum class Outcome { stable, growth, blowup };
const char* outcome_name(Outcome o);

struct StabilityPoint {
  std::string model, integrator;
  double stiffness, dt;
  Outcome outcome;
  double energy_ratio;  // the run's largest kinetic energy over the reference run's (NaN for a blowup)
  double late_growth;   // its last quarter's largest kinetic energy over its first quarter's
};

struct CriticalDt {
  std::string model, integrator;
  double stiffness;
  double measured;   // s; 0 when every dt tried was unstable (down to `lowest`)
  double lowest;     // the smallest dt tried
  double predicted;  // s
  std::string theory;
  double estimate;  // s: the model's own stable_dt for the scene's first state (ForceModel::stable_dt)
};

// One classified run of a model's stability scene (in scenes_dir) at this stiffness and dt, against the
// reference run's largest kinetic energy.
StabilityPoint stability_run(const std::string& model, const std::string& integrator, double stiffness,
                             double dt, double reference_energy, const std::string& scenes_dir,
                             const Registry& registry);

// The reference run's largest kinetic energy: leapfrog at a 32nd of the model's predicted step.
double reference_energy(const std::string& model, double stiffness, const std::string& scenes_dir,
                        const Registry& registry);

// The theoretical critical dt of a pair at a stiffness (0: none is stable) and what it is.
CriticalDt predicted_critical(const std::string& model, const std::string& integrator, double stiffness,
                              const std::string& scenes_dir, const Registry& registry);

// From predicted / 8 (moved down while unstable) up by sqrt(2) to the first unstable dt (at most predicted
// * 8), then bisection between it and the last stable one; each classified run is appended to `map`.
CriticalDt find_critical(const std::string& model, const std::string& integrator, double stiffness,
                         double reference_energy, const std::string& scenes_dir, const Registry& registry,
                         std::vector<StabilityPoint>& map);

// The stiffnesses a model is mapped over (its stiffness parameter's values; {0} for a model without one).
std::vector<double> stability_stiffnesses(const std::string& model, const Registry& registry);

}  // namespace forcelab
