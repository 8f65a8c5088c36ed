#pragma once
// Stability maps: where each model x integrator pair goes unstable, measured against theory.
//
// A run advances a small standard scene for a fixed simulated time with the run guard's dt limit off (its
// finiteness check stays on) and is classified:
//   blowup  a position or velocity stopped being finite;
//   growth  the energy grew beyond a bound: the largest kinetic energy of the run is more than
//           kEscapeBound times that of a reference run (leapfrog at a 32nd of the predicted step), or the
//           largest of its last quarter more than kGrowthBound times that of its first quarter;
//   stable  neither.
// The critical dt is the boundary between stable and unstable runs, found by bisection in log dt.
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

// Bisection in log dt between predicted / 8 (moved down while unstable) and predicted * 8; each classified
// run is appended to `map`.
CriticalDt find_critical(const std::string& model, const std::string& integrator, double stiffness,
                         double reference_energy, const std::string& scenes_dir, const Registry& registry,
                         std::vector<StabilityPoint>& map);

// The stiffnesses a model is mapped over (its stiffness parameter's values; {0} for a model without one).
std::vector<double> stability_stiffnesses(const std::string& model, const Registry& registry);

}  // namespace forcelab
