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

StabilityScene stability_scene(const std::string& model, const std::string& integrator, double stiffness,
                               const std::string& scenes_dir, const Registry& registry) {
  const std::string k = fmt::format("{:.9g}", stiffness);
  const std::vector<std::string> common = {"simulation.integrator=\"" + integrator + "\""};
  if (model == "spring_mass") {
    // d* = d0 / 2 = 1 mm with k = alpha; particles at -/+ (d* + A) / 2 with A = d0 / 100 = 0.02 mm
    std::vector<std::string> o = common;
    for (const char* s : {"spring_mass.stiffness=", "spring_mass.attraction="}) o.push_back(s + k);
    o.push_back("block.0.min=[-0.00101,-0.0005,-0.0005]");
    o.push_back("block.1.min=[0.00001,-0.0005,-0.0005]");
    Scene scene = load_scene(scenes_dir + "/oscillator.toml", o, registry);
    const double w = std::sqrt(2.0 * 2.0 * stiffness / param(scene.model_parameters, "particle_mass"));
    return {std::move(scene), 20.0 * 2.0 * std::numbers::pi / w};
  }
  if (model == "sph") {
    std::vector<std::string> o = common;
    o.push_back("sph.gas_stiffness=" + k);
    return {load_scene(scenes_dir + "/resting_block.toml", o, registry), 0.2};
  }
  throw InputError(fmt::format("no stability scene for model '{}'", model));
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

std::vector<double> stability_stiffnesses(const std::string& model) {
  if (model == "spring_mass") return {25.0, 50.0, 100.0};
  if (model == "sph") return {1.5, 6.0, 24.0};
  return {};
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
    if (r.energy_ratio > kEscapeBound || r.late_growth > kGrowthBound) r.outcome = Outcome::growth;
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
  CriticalDt c{model, integrator, stiffness, 0.0, 0.0, 0.0, ""};
  if (model == "spring_mass") {
    const double w = std::sqrt(2.0 * 2.0 * stiffness / param(s.scene.model_parameters, "particle_mass"));
    if (integrator == "rk4")
      c.predicted = 2.0 * std::numbers::sqrt2 / w, c.theory = "2.83/w";
    else if (integrator == "explicit_euler")  // energy grows by exp(w^2 dt t): the bound is passed at
      c.predicted = std::log(kGrowthBound) / (w * w * 0.75 * s.duration),  // 3/4 of the run
          c.theory =
              "none: energy grows as exp(w^2 dt t); the growth bound is passed at ln 1.5 / (0.75 w^2 t)";
    else
      c.predicted = 2.0 / w, c.theory = "2/w";
  } else {
    const double h = param(s.scene.model_parameters, "kernel_length");
    c.predicted = 0.4 * h / std::sqrt(param(s.scene.model_parameters, "gas_stiffness"));
    c.theory = "CFL 0.4 h / c";
  }
  return c;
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
  double lo = scale / 8.0, hi = scale * 8.0;
  bool hi_known_unstable = false;
  while (!run(lo) && lo > scale / 512.0) hi = lo, lo /= 4.0, hi_known_unstable = true;
  c.lowest = lo;
  if (map.back().outcome != Outcome::stable) return c;  // unstable at every dt tried
  if (!hi_known_unstable && run(hi)) {
    c.measured = hi;  // stable up to the largest dt tried
    return c;
  }
  for (int i = 0; i < 10; ++i) {
    const double mid = std::sqrt(lo * hi);
    (run(mid) ? lo : hi) = mid;
  }
  c.measured = std::sqrt(lo * hi);
  return c;
}

}  // namespace forcelab
