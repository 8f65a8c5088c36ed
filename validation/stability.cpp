#include "validation/stability.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/core.h>

#include "core/diagnostics.h"
#include "core/error.h"
#include "core/overrides.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "validation/validation.h"

namespace forcelab {

namespace {

// The stability scene of a model at a stiffness, with the simulated time its runs cover and how they are
// classified.
struct StabilityScene {
  Scene scene;
  double duration;      // s
  double escape_bound;  // on the largest kinetic energy, in the reference run's
};

const ModelEntry& entry_of(const std::string& model, const Registry& registry) {
  const ModelEntry* entry = registry.find_model(model);
  if (!entry) throw InputError(fmt::format("stability: no model '{}'", model));
  return *entry;
}

// The model's stability scene at this stiffness (ModelTesting), or the setup's, without its duration.
Scene stability_scene_only(const ModelEntry& entry, const std::string& integrator, double stiffness,
                           const StabilitySetup& setup, const Registry& registry) {
  const ModelTesting& t = entry.testing;
  Overrides o(setup.overrides);
  o.set("simulation.model", entry.name).set("simulation.integrator", integrator);
  if (!t.stiffness.empty()) o.set(entry.name + "." + t.stiffness, stiffness, 9);  // the map's digits
  if (!setup.scene.empty()) return load_scene(setup.scene, o.lines(), registry);
  if (t.stability_overrides) o.add(t.stability_overrides(stiffness));
  if (t.stability_scene.empty()) return parse_scene(t.scene, entry.name + " test scene", o.lines(), registry);
  return load_scene(scene_path(setup.scenes_dir, t.stability_scene, entry.name), o.lines(), registry);
}

// The model's own stable step for the scene's first state.
double estimate_of(const Scene& scene, const Registry& registry) {
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  return sim.stable_dt();
}

// The theory's critical dt, or the model's own estimate (always, on a scene the setup names: the model's
// theory is that of its own stability scene).
StabilityTheory theory_of(const ModelEntry& entry, const Scene& scene, const std::string& integrator,
                          double duration, const StabilitySetup& setup, const Registry& registry) {
  if (entry.testing.theory && setup.scene.empty())
    return entry.testing.theory(scene.model_parameters, integrator, duration);
  return {estimate_of(scene, registry), "the model's stable_dt"};
}

StabilityScene stability_scene(const std::string& model, const std::string& integrator, double stiffness,
                               const StabilitySetup& setup, const Registry& registry) {
  const ModelEntry& entry = entry_of(model, registry);
  Scene scene = stability_scene_only(entry, integrator, stiffness, setup, registry);
  const bool own = setup.scene.empty();
  const double duration =
      setup.duration_factor * (own && entry.testing.stability_duration
                                   ? entry.testing.stability_duration(scene.model_parameters, integrator)
                                   : 400.0 * theory_of(entry, scene, "leapfrog", 0.0, setup, registry).dt);
  return {std::move(scene), duration, entry.testing.stability_escape_bound};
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

// Steps the scene for its duration at dt, or until the largest kinetic energy passes stop_above; returns
// the largest kinetic energy of the whole run and of its first and last quarters. Throws NumericalError
// where the run guard's finiteness check trips.
struct Energies {
  double all = 0.0, first = 0.0, last = 0.0;
  bool stopped = false;  // the energy passed stop_above
};
Energies run_energies(const StabilityScene& s, double dt, double stop_above, const Registry& registry) {
  Simulation sim = make_simulation(s.scene, registry, make_particles(s.scene));
  sim.set_guard_factor(std::numeric_limits<double>::infinity());
  sim.set_energy_limit(std::numeric_limits<double>::infinity());
  const long steps = std::max(kLeastSteps, std::lround(s.duration / dt));
  const double mass = sim.model().particle_mass();
  Energies e;
  for (long k = 0; k < steps; ++k) {
    sim.step(dt);
    const double ke = measure(sim.particles(), mass).kinetic_energy;
    e.all = std::max(e.all, ke);
    if (4 * k < steps) e.first = std::max(e.first, ke);
    if (4 * k >= 3 * steps) e.last = std::max(e.last, ke);
    if (e.all > stop_above) {
      e.stopped = true;
      break;
    }
  }
  return e;
}

}  // namespace

StabilityPoint stability_run(const std::string& model, const std::string& integrator, double stiffness,
                             double dt, const ReferenceEnergy& reference, const StabilitySetup& setup,
                             const Registry& registry) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  StabilityPoint r{model, integrator, stiffness, dt, Outcome::stable, nan, nan};
  try {
    const StabilityScene s = stability_scene(model, integrator, stiffness, setup, registry);
    const Energies e = run_energies(s, dt, s.escape_bound * reference.all, registry);
    r.energy_ratio = e.all / reference.all;
    const double before = std::max(e.first, reference.last);
    if (!e.stopped) r.late_growth = before > 0.0 ? e.last / before : 1.0;
    if (e.stopped || r.late_growth > kGrowthBound) r.outcome = Outcome::growth;
  } catch (const NumericalError&) {
    r.outcome = Outcome::blowup;
  }
  return r;
}

ReferenceEnergy reference_energy(const std::string& model, double stiffness, const StabilitySetup& setup,
                                 const Registry& registry, const std::string& integrator) {
  const double dt = predicted_critical(model, "leapfrog", stiffness, setup, registry).predicted / 8.0;
  StabilityScene s = stability_scene(model, "leapfrog", stiffness, setup, registry);
  s.duration = stability_scene(model, integrator, stiffness, setup, registry).duration;
  const Energies e = run_energies(s, dt, std::numeric_limits<double>::infinity(), registry);
  return {e.all, e.last};
}

CriticalDt predicted_critical(const std::string& model, const std::string& integrator, double stiffness,
                              const StabilitySetup& setup, const Registry& registry) {
  const StabilityScene s = stability_scene(model, integrator, stiffness, setup, registry);
  const StabilityTheory t =
      theory_of(entry_of(model, registry), s.scene, integrator, s.duration, setup, registry);
  return {model, integrator, stiffness, 0.0, 0.0, t.dt, t.text, estimate_of(s.scene, registry), s.duration};
}

CriticalDt find_critical(const std::string& model, const std::string& integrator, double stiffness,
                         const ReferenceEnergy& reference, const StabilitySetup& setup,
                         const Registry& registry, std::vector<StabilityPoint>& map) {
  CriticalDt c = predicted_critical(model, integrator, stiffness, setup, registry);
  auto run = [&](double dt) {
    map.push_back(stability_run(model, integrator, stiffness, dt, reference, setup, registry));
    c.lowest = c.lowest > 0.0 ? std::min(c.lowest, dt) : dt;
    return map.back().outcome == Outcome::stable;
  };
  // The bracket [lo, hi], stable at lo and not at hi, from the estimate (the prediction without one) by
  // factors of 2: at most 64 times above it, 4096 times below it (explicit Euler's limit lies far below).
  const double start = std::isfinite(c.estimate) && c.estimate > 0.0 ? c.estimate : c.predicted;
  if (!std::isfinite(start) || !(start > 0.0)) return c;  // no step to start from: nothing measured
  double lo = start, hi = start;
  if (run(start)) {
    do {
      lo = hi;
      if (hi >= 64.0 * start) {
        c.measured = hi;  // stable up to the largest dt tried
        return c;
      }
      hi *= 2.0;
    } while (run(hi));
  } else {
    do {
      hi = lo;
      if (lo <= start / 4096.0) return c;  // unstable at every dt tried
      lo /= 2.0;
    } while (!run(lo));
  }
  while (hi / lo > 1.0 + kCriticalTolerance) {
    const double mid = std::sqrt(lo * hi);
    (run(mid) ? lo : hi) = mid;
  }
  c.measured = std::sqrt(lo * hi);
  return c;
}

StabilityStudy stability_study(const std::string& model, double stiffness,
                               const std::vector<std::string>& integrators, const StabilitySetup& setup,
                               const Registry& registry, bool grid) {
  StabilityStudy study;
  // The reference run depends on the stiffness and the runs' duration alone: one for every integrator
  // whose runs last as long.
  std::map<double, ReferenceEnergy> references;
  for (const auto& integrator : integrators) {
    const double duration = predicted_critical(model, integrator, stiffness, setup, registry).duration;
    if (!references.count(duration))
      references[duration] = reference_energy(model, stiffness, setup, registry, integrator);
    const ReferenceEnergy& reference = references[duration];
    std::vector<StabilityPoint> map;
    study.critical.push_back(find_critical(model, integrator, stiffness, reference, setup, registry, map));
    const double scale = study.critical.back().predicted;
    for (int e = -3; e <= 3 && grid; ++e) {
      const double dt = scale * std::ldexp(1.0, e);
      if (std::none_of(map.begin(), map.end(), [&](const StabilityPoint& p) { return p.dt == dt; }))
        map.push_back(stability_run(model, integrator, stiffness, dt, reference, setup, registry));
    }
    study.map.insert(study.map.end(), map.begin(), map.end());
  }
  return study;
}

}  // namespace forcelab
