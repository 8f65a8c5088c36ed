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
// Scenes and theory:
//   spring_mass  scenes/validation/oscillator.toml at amplitude d0/100 (so the pair stays in contact
//                however the scheme distorts its orbit), stiffness = cohesion = k, for 20 periods.
//                w = sqrt(2 (k + alpha) / M): symplectic Euler and leapfrog are stable up to 2/w, RK4 up
//                to 2 sqrt(2)/w, explicit Euler at no dt: its energy grows by exp(w^2 dt t) over t, so the
//                growth bound is passed at dt = ln(kGrowthBound) / (0.75 w^2 t), which is its prediction;
//   sph          scenes/validation/resting_block.toml with gas stiffness k, for 0.2 s. The prediction is
//                the model's CFL step at rest, 0.4 h / sqrt(k_gas).
#include <string>
#include <vector>

#include "core/registry.h"

namespace forcelab {

constexpr double kGrowthBound = 1.5, kEscapeBound = 100.0;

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

// The stiffnesses each model is mapped over.
std::vector<double> stability_stiffnesses(const std::string& model);

}  // namespace forcelab
