#include "validation/stability.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/core.h>

#include "core/diagnostics.h"
#include "core/error.h"
#include "core/scene.h"

namespace forcelab {

namespace {

// The stability scene of a model at a stiffness, with the simulated time its runs cover.
struct StabilityScene {
  Scene scene;
  double duration;  // s
};

const ModelEntry& entry_of(const std::string& model, const Registry& registry) {
  const ModelEntry* entry = registry.find_model(model);
  if (!entry) throw InputError(fmt::format("stability: no model '{}'", model));
  return *entry;
}

// The model's stability scene at this stiffness (ModelTesting), without its duration.
Scene stability_scene_only(const ModelEntry& entry, const std::string& integrator, double stiffness,
                           const std::string& scenes_dir, const Registry& registry) {
  const ModelTesting& t = entry.testing;
  std::vector<std::string> o = {"simulation.model=\"" + entry.name + "\"",
                                "simulation.integrator=\"" + integrator + "\""};
  if (!t.stiffness.empty()) o.push_back(fmt::format("{}.{}={:.9g}", entry.name, t.stiffness, stiffness));
  if (t.stability_overrides)
    for (auto& extra : t.stability_overrides(stiffness)) o.push_back(std::move(extra));
  if (t.stability_scene.empty()) return parse_scene(t.scene, entry.name + " test scene", o, registry);
  return load_scene(scenes_dir + "/" + t.stability_scene + ".toml", o, registry);
}

// The model's own stable step for the scene's first state.
double estimate_of(const Scene& scene, const Registry& registry) {
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  return sim.stable_dt();
}

// The theory's critical dt, or the model's own estimate.
StabilityTheory theory_of(const ModelEntry& entry, const Scene& scene, const std::string& integrator,
                          double duration, const Registry& registry) {
  if (entry.testing.theory) return entry.testing.theory(scene.model_parameters, integrator, duration);
  return {estimate_of(scene, registry), "the model's stable_dt"};
}

StabilityScene stability_scene(const std::string& model, const std::string& integrator, double stiffness,
                               const std::string& scenes_dir, const Registry& registry) {
  const ModelEntry& entry = entry_of(model, registry);
  Scene scene = stability_scene_only(entry, integrator, stiffness, scenes_dir, registry);
  const double duration = entry.testing.stability_duration
                              ? entry.testing.stability_duration(scene.model_parameters)
                              : 400.0 * theory_of(entry, scene, "leapfrog", 0.0, registry).dt;
  return {std::move(scene), duration};
}

}  // namespace

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::stable:
      return "stable";
    case Outcome::growth:
      return "growth";
    case Outcome::blowup:
      return "blowup";
  }
  return "?";
}

std::vector<double> stability_stiffnesses(const std::string& model, const Registry& registry) {
  const ModelEntry& entry = entry_of(model, registry);
  if (!entry.testing.stability_stiffnesses.empty()) return entry.testing.stability_stiffnesses;
  if (entry.testing.stiffness.empty()) return {0.0};
  return {param(defaults_of(entry.parameters), entry.testing.stiffness)};
}

namespace {

// Steps the scene for its duration at dt; returns the largest kinetic energy of the whole run and of its
// first and last quarters. Throws NumericalError where the run guard's finiteness check trips.
struct Energies {
  double all = 0.0, first = 0.0, last = 0.0;
};
Energies run_energies(const StabilityScene& s, double dt, const Registry& registry) {
  Simulation sim = make_simulation(s.scene, registry, make_particles(s.scene));
  sim.set_guard_factor(std::numeric_limits<double>::infinity());
  sim.set_energy_limit(std::numeric_limits<double>::infinity());
  const long steps = std::max(4L, std::lround(s.duration / dt));
  const double mass = sim.model().particle_mass();
  Energies e;
  for (long k = 0; k < steps; ++k) {
    sim.step(dt);
    const double ke = measure(sim.particles(), mass).kinetic_energy;
    e.all = std::max(e.all, ke);
    if (4 * k < steps) e.first = std::max(e.first, ke);
    if (4 * k >= 3 * steps) e.last = std::max(e.last, ke);
  }
  return e;
}

}  // namespace

StabilityPoint stability_run(const std::string& model, const std::string& integrator, double stiffness,
                             double dt, double reference, const std::string& scenes_dir,
                             const Registry& registry) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  StabilityPoint r{model, integrator, stiffness, dt, Outcome::stable, nan, nan};
  try {
    const Energies e =
        run_energies(stability_scene(model, integrator, stiffness, scenes_dir, registry), dt, registry);
    r.energy_ratio = e.all / reference;
    r.late_growth = e.first > 0.0 ? e.last / e.first : 1.0;
    const double escape = entry_of(model, registry).testing.stability_escape_bound;
    if (r.energy_ratio > escape || r.late_growth > kGrowthBound) r.outcome = Outcome::growth;
  } catch (const NumericalError&) {
    r.outcome = Outcome::blowup;
  }
  return r;
}

double reference_energy(const std::string& model, double stiffness, const std::string& scenes_dir,
                        const Registry& registry) {
  const double dt = predicted_critical(model, "leapfrog", stiffness, scenes_dir, registry).predicted / 32.0;
  return run_energies(stability_scene(model, "leapfrog", stiffness, scenes_dir, registry), dt, registry).all;
}

CriticalDt predicted_critical(const std::string& model, const std::string& integrator, double stiffness,
                              const std::string& scenes_dir, const Registry& registry) {
  const StabilityScene s = stability_scene(model, integrator, stiffness, scenes_dir, registry);
  const StabilityTheory t = theory_of(entry_of(model, registry), s.scene, integrator, s.duration, registry);
  return {model, integrator, stiffness, 0.0, 0.0, t.dt, t.text, estimate_of(s.scene, registry)};
}

CriticalDt find_critical(const std::string& model, const std::string& integrator, double stiffness,
                         double reference, const std::string& scenes_dir, const Registry& registry,
                         std::vector<StabilityPoint>& map) {
  CriticalDt c = predicted_critical(model, integrator, stiffness, scenes_dir, registry);
  const double scale = c.predicted;
  auto run = [&](double dt) {
    map.push_back(stability_run(model, integrator, stiffness, dt, reference, scenes_dir, registry));
    return map.back().outcome == Outcome::stable;
  };
  double lo = scale / 8.0;
  while (!run(lo) && lo > scale / 512.0) lo /= 4.0;
  c.lowest = lo;
  if (map.back().outcome != Outcome::stable) return c;  // unstable at every dt tried
  double hi = lo * std::numbers::sqrt2;
  while (run(hi)) {
    lo = hi;
    if (hi >= scale * 8.0) {
      c.measured = hi;  // stable up to the largest dt tried
      return c;
    }
    hi *= std::numbers::sqrt2;
  }
  for (int i = 0; i < 7; ++i) {
    const double mid = std::sqrt(lo * hi);
    (run(mid) ? lo : hi) = mid;
  }
  c.measured = std::sqrt(lo * hi);
  return c;
}

}  // namespace forcelab
