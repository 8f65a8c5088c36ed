// The run guard (Simulation::step): a non-finite state, a dt far beyond the model's stable step or a growing
// energy stops a run with one message naming the step, the time and the particle (or the energy), exit code 3
// from the command line, and never a NaN in an output file. And the stability tool's critical dt against
// theory.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <fmt/core.h>
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "helpers.h"
#include "validation/stability.h"

using namespace forcelab;

namespace {

const std::string kScene = test::kSmallScene;

bool all_finite(const ParticleSet& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (float v : {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i]})
      if (!std::isfinite(v)) return false;
  return true;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("the guard stops an sph run whose dt is far above its CFL step before anything is non-finite",
          "[guard]") {
  const Registry reg = builtin_registry();
  // At rest the CFL step is 0.15 h / sqrt(k_gas) = 0.785 ms; 20 ms is 25 times it.
  const Scene scene = parse_scene(kScene, "guard", {"simulation.dt=0.02", "simulation.steps=20"}, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  sim.keep_last_good(true);
  std::string message;
  try {
    for (long s = 0; s < scene.steps; ++s) sim.step(scene.dt);
  } catch (const NumericalError& e) {
    message = e.what();
  }
  INFO(message);
  CHECK(message.find("step 1,") == 0);
  CHECK(message.find("stable step") != std::string::npos);
  CHECK(all_finite(sim.particles()));  // stopped on the dt, not on a NaN
  REQUIRE(sim.last_good());
  const ParticleSet& before = *sim.last_good();  // the state before the failed step: the initial one
  const ParticleSet initial = make_particles(scene);
  bool same = true;
  for (std::size_t i = 0; i < before.size(); ++i)
    same = same && before.x[i] == initial.x[before.id[i]] && before.vx[i] == 0.0f;
  CHECK(same);
}

TEST_CASE("the guard names the particle that stopped being finite", "[guard]") {
  const Registry reg = builtin_registry();
  // Two particles 2 cm apart, beyond each other's reach (h = 6.4 mm), so only the broken one goes bad.
  const Scene scene = parse_scene(kScene, "guard", {"block.0.count=[2,1,1]", "block.0.spacing=0.02"}, reg);
  ParticleSet p = make_particles(scene);
  p.vx[1] = std::numeric_limits<float>::infinity();  // id 1
  Simulation sim = make_simulation(scene, reg, std::move(p));
  try {
    sim.step(scene.dt);
    FAIL("no error");
  } catch (const NumericalError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("step 1, t = 0.0005 s: particle 1 has a non-finite position") == 0);
  }
}

TEST_CASE("forcelab run: a run the guard stops exits 3 with one line and writes no NaN", "[guard][cli]") {
  const std::string scene = test::temp_file("guard.toml", kScene);
  const std::string dump = test::temp_file("guard_dump.csv", ""),
                    diag = test::temp_file("guard_diag.csv", "");
  const auto r = test::run_forcelab("run " + scene + " --dt 0.02 --dump " + dump + " --diagnostics " + diag);
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find("step 1, t = 0.02 s: dt = 0.02 s is more than 3 times the model's stable step") !=
        std::string::npos);
  const std::string dumped = read(dump), diagnosed = read(diag);
  CHECK(std::count(dumped.begin(), dumped.end(), '\n') == 1 + 216);  // the last good state: the initial one
  CHECK(std::count(diagnosed.begin(), diagnosed.end(), '\n') == 1 + 1);  // header and the initial row
  for (const std::string* text : {&dumped, &diagnosed}) {
    CHECK(text->find("nan") == std::string::npos);
    CHECK(text->find("inf") == std::string::npos);
  }
}

TEST_CASE("stability: measured critical dt of the undamped oscillator against theory", "[stability]") {
  // Leapfrog goes unstable at w dt = 2, RK4 at 2 sqrt(2); the bisection narrows the bracket to 2%, so the
  // geometric mean is within 1% of the limit and 3% is the bound. The bracket takes at least two runs
  // (a stable and an unstable one) and the bisection six (a factor 2 to 1.02: 2^(1/64) < 1.02 < 2^(1/32)).
  const Registry reg = builtin_registry();
  const std::string scenes = test::source_path("scenes/validation");
  StabilitySetup setup;
  setup.scenes_dir = scenes;
  const ReferenceEnergy reference = reference_energy("spring_mass", 50.0, setup, reg);
  for (const char* integrator : {"leapfrog", "rk4"}) {
    INFO(integrator);
    std::vector<StabilityPoint> map;
    const CriticalDt c = find_critical("spring_mass", integrator, 50.0, reference, setup, reg, map);
    CHECK(c.measured / c.predicted == Approx(1.0).margin(0.03));
    REQUIRE(map.size() >= 8);
    CHECK(std::any_of(map.begin(), map.end(),
                      [](const StabilityPoint& p) { return p.outcome != Outcome::stable; }));
  }
}

TEST_CASE("stress: random scenes either stay finite or stop with the guard's message, never NaN",
          "[guard][stress]") {
  // 300 scenes: 1 to 400 particles scattered in the box or crowded into one cell, some coincident, some
  // outside the box (one 10 m away), velocities up to 50 m/s, either model and integrator, stiffness and
  // viscosity or damping across their ranges (0 included), walls on or off, dt from 1 us to 20 ms. Each
  // runs 20 steps.
  const Registry reg = builtin_registry();
  std::mt19937 rng(2026);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (double(rng()) / 4294967296.0); };
  auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, uniform(0.0, 1.0)); };
  const char* integrators[] = {"explicit_euler", "symplectic_euler", "leapfrog", "rk4"};
  int stopped = 0, finished = 0;
  for (int run = 0; run < 300; ++run) {
    const bool sph = rng() % 2 == 0;
    std::vector<std::string> o = {
        fmt::format("simulation.model=\"{}\"", sph ? "sph" : "spring_mass"),
        fmt::format("simulation.integrator=\"{}\"", integrators[rng() % 4]),
        fmt::format("simulation.dt={:.6g}", log_uniform(1e-6, 2e-2)),
        fmt::format("walls.enabled={}", rng() % 2 == 0 ? "true" : "false"),
        sph ? fmt::format("sph.gas_stiffness={:.6g}", log_uniform(0.01, 1e3))
            : fmt::format("spring_mass.stiffness={:.6g}", log_uniform(0.01, 1e4)),
        sph ? fmt::format("sph.viscosity={:.6g}", rng() % 4 == 0 ? 0.0 : log_uniform(1e-4, 10.0))
            : fmt::format("spring_mass.damping={:.6g}", rng() % 4 == 0 ? 0.0 : log_uniform(1e-5, 1.0))};
    INFO("run " << run);
    const Scene scene = parse_scene(kScene, "stress", o, reg);
    const std::size_t n = run < 2 ? std::size_t(run) + 1 : 1 + rng() % 400;  // one and two particles too
    // A fifth of the scenes crowd every particle into one cell's width (0.1 mm); the rest fill the box.
    const double lo = rng() % 5 == 0 ? 0.02 : -0.01, hi = lo == 0.02 ? 0.0201 : 0.06;  // box [0, 0.05]^3
    ParticleSet p(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t twin = i > 0 && rng() % 10 == 0 ? rng() % i : n;  // a tenth coincide with another
      for (auto [x, v] : {std::pair{&p.x, &p.vx}, std::pair{&p.y, &p.vy}, std::pair{&p.z, &p.vz}}) {
        (*x)[i] = twin < n ? (*x)[twin] : float(uniform(lo, hi));
        (*v)[i] = float(uniform(-1.0, 1.0) * (rng() % 8 == 0 ? 50.0 : 1.0));  // an eighth hit walls fast
      }
    }
    if (rng() % 10 == 0) p.x[0] = 10.0f;  // far outside the domain
    Simulation sim = make_simulation(scene, reg, std::move(p));
    try {
      for (int s = 0; s < 20; ++s) sim.step(scene.dt);
      CHECK(all_finite(sim.particles()));
      ++finished;
    } catch (const NumericalError& e) {
      const std::string m = e.what();
      CHECK(m.rfind("step ", 0) == 0);
      CHECK(m.find("particle ") != std::string::npos);
      ++stopped;
    }
  }
  CHECK(finished > 0);  // both outcomes occur: the scenes span stable and unstable settings
  CHECK(stopped > 0);
}

namespace {

// Total energy of a spring_mass state with shear and damping off, by brute force: kinetic plus, for each
// pair in contact (d < d0), U(d) = k (d0 - d)^2 / 2 + alpha (d^2 - d0^2) / 2, whose force is the contact
// law's spring and cohesion.
double spring_energy(const ParticleSet& p, double mass, double k, double alpha, double d0) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e += 0.5 * mass * (double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i]);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = double(p.x[j]) - p.x[i], dy = double(p.y[j]) - p.y[i], dz = double(p.z[j]) - p.z[i];
      const double d2 = dx * dx + dy * dy + dz * dz, d = std::sqrt(d2);
      if (d < d0) e += 0.5 * k * (d0 - d) * (d0 - d) + 0.5 * alpha * (d2 - d0 * d0);
    }
  }
  return e;
}

// A chain of 16 particles along x held together by cohesion: k = 3 alpha puts its rest spacing at
// 0.75 d0, so only neighbours touch (the next ones sit at 1.5 d0). (A cubic lattice of central springs
// has no shear stiffness and folds until its diagonals touch.) Random velocities along x of w times 1%
// of the spacing make a vibration of that size (large enough that float rounding of the positions,
// 2e-9 m, stays far below it), far from moving any pair across d0, where the energy is a smooth function
// of the state.
struct Chain {
  static constexpr double k = 30.0, alpha = 10.0, d0 = 0.002, spacing = 0.75 * d0, mass = 5e-5;
  Simulation sim;
  double rest;  // the energy of the chain at rest
  double energy() const { return spring_energy(sim.particles(), mass, k, alpha, d0); }
};

Chain vibrating_chain(const std::string& integrator) {
  const Registry reg = builtin_registry();
  const std::string scene_text =
      fmt::format(R"(
[simulation]
model = "spring_mass"
integrator = "{}"
dt = 1.0
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.05]
gravity = [0, 0, 0]
[walls]
enabled = false
[[block]]
min = [0, 0, 0]
count = [16, 1, 1]
spacing = {}
[spring_mass]
particle_mass = {}
particle_radius = {}
stiffness = {}
attraction = {}
damping = 0
shear = 0
)",
                  integrator, Chain::spacing, Chain::mass, Chain::d0 / 2, Chain::k, Chain::alpha);
  const Scene scene = parse_scene(scene_text, "soak", {}, reg);
  ParticleSet p = make_particles(scene);
  std::mt19937 rng(7);
  const double w = std::sqrt(2.0 * (Chain::k + Chain::alpha) / Chain::mass), kick = w * 1e-2 * Chain::spacing;
  const double rest = spring_energy(p, Chain::mass, Chain::k, Chain::alpha, Chain::d0);  // velocities still 0
  for (std::size_t i = 0; i < p.size(); ++i)
    p.vx[i] = float(kick * (2.0 * double(rng()) / 4294967296.0 - 1.0));
  return {make_simulation(scene, reg, std::move(p)), rest};
}

}  // namespace

TEST_CASE("soak: 100,000 leapfrog steps of an undamped spring chain keep its energy", "[guard][soak]") {
  // The test holds the vibration energy (the total less that of the chain at rest) to 1%: at
  // w_max dt = 0.12 leapfrog's energy error oscillates by about (w dt)^2 / 8 = 0.2%; measured 0.21%
  // (release build) and 0.06% (without -march=native). The guard watches the energy all along.
  Chain c = vibrating_chain("leapfrog");
  const double dt = 0.1 * c.sim.stable_dt();
  const double e0 = c.energy() - c.rest;
  // The model's energy (grid pair pass, bond lengths from float differences) against the brute-force sum
  // (double differences): measured 7.1e-12 J apart. Bound: each of the 15 bonds' force, at most
  // k (d0 - spacing) = 0.015 N, through the float rounding of its length, ~1e-10 m, is 2.3e-11 J in all;
  // 1e-10 J leaves 4x that (the binding energy is 7.5e-5 J).
  CHECK(c.sim.energy()->total() == Approx(c.energy()).epsilon(0).margin(1e-10));
  for (int s = 0; s < 100000; ++s) c.sim.step(dt);
  CHECK(c.energy() - c.rest == Approx(e0).epsilon(0.01));
}

TEST_CASE("soak: the guard stops explicit Euler on the same chain when its energy grows", "[guard][soak]") {
  // Explicit Euler multiplies each mode's energy by 1 + (w dt)^2 per step, 1.4% at the stiffest mode: the
  // chain gains energy until it comes apart, finite and slow all along (the guard's other checks pass).
  Chain c = vibrating_chain("explicit_euler");
  const double dt = 0.1 * c.sim.stable_dt();
  long stopped_at = -1;
  std::string message;
  try {
    for (int s = 0; s < 100000; ++s) c.sim.step(dt);
  } catch (const NumericalError& e) {
    stopped_at = c.sim.steps_done();
    message = e.what();
  }
  INFO(message);
  REQUIRE(stopped_at > 0);
  CHECK(message.find("total energy has grown") != std::string::npos);
  CHECK(message.find("explicit_euler is unstable") != std::string::npos);
  CHECK(all_finite(c.sim.particles()));
}
