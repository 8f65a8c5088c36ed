// Integrated state (ParticleSet::integrated()): each integrator advances it in its own scheme, to its own
// order; checkpoints carry it; `forcelab check` compares it bitwise and checks a declared conserved total.
// The model is tests/test_models.cpp's exchange.
#include <cmath>
#include <string>

#include <fmt/core.h>
#include <catch2/catch.hpp>

#include "core/model_testing.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/checkpoint.h"
#include "engine/simulation.h"
#include "helpers.h"
#include "validation/conformance.h"

namespace forcelab {
ModelEntry exchange_entry();  // tests/test_models.cpp
}

using namespace forcelab;
using Status = CheckResult::Status;

namespace {

Registry with_exchange() {
  Registry r = builtin_registry();
  r.add(exchange_entry());
  return r;
}

// Two particles 2 mm apart along x, the second moving away at 0.1 m/s, exchanging nothing (k = 0) and
// producing s = 1 m/s per pair: q' = w(r(t)), r = r0 + v t, for T = 0.05 s in `steps` steps.
Scene pair_scene(const std::string& integrator, long steps) {
  return parse_scene(fmt::format(R"(
[simulation]
model = "exchange"
integrator = "{}"
dt = {:.17g}
steps = {}
[domain]
min = [-0.02, -0.02, -0.02]
max = [0.03, 0.02, 0.02]
gravity = [0, 0, 0]
[walls]
enabled = false
[[block]]
min = [-0.0005, -0.0005, -0.0005]
count = [1, 1, 1]
spacing = 0.001
[[block]]
min = [0.0015, -0.0005, -0.0005]
count = [1, 1, 1]
spacing = 0.001
velocity = [0.1, 0, 0]
[exchange]
k = 0
s = 1
)",
                                 integrator, 0.05 / double(steps), steps),
                     "pair.toml", {}, with_exchange());
}

// |q(T) - exact| of the first particle, q(0) = its x = 0: the integral of w(r) dr / v from r0 to r1.
double pair_error(const std::string& integrator, long steps) {
  const Scene scene = pair_scene(integrator, steps);
  Simulation sim = make_simulation(scene, with_exchange(), make_particles(scene));
  for (long s = 0; s < steps; ++s) sim.step(scene.dt);
  const ParticleSet& p = sim.particles();
  const float q = p.column(p.find_column("heat"))[p.index_by_id()[0]];
  const double R = 0.01, v = 0.1;
  auto antiderivative = [&](double u) {
    return u - 2 * u * u * u / (3 * R * R) + std::pow(u, 5) / (5 * std::pow(R, 4));
  };
  const double exact = (antiderivative(0.002 + v * 0.05) - antiderivative(0.002)) / v;
  return std::abs(double(q) - exact);
}

}  // namespace

TEST_CASE("every integrator advances integrated state to its own order", "[integrated]") {
  // q' depends on the positions alone (the particles drift): Euler's rectangle rule is order 1, leapfrog's
  // half kicks the trapezoid rule, order 2, rk4 Simpson's rule, order 4 (its error here exactly dt^4 times
  // q's fourth derivative, a constant). Observed orders from halving dt, within 0.25 of the theory; measured
  // 0.997, 0.997, 2.005 and 4.03.
  for (const auto& [integrator, order, steps] :
       {std::tuple{"explicit_euler", 1.0, 20L}, std::tuple{"symplectic_euler", 1.0, 20L},
        std::tuple{"leapfrog", 2.0, 20L}, std::tuple{"rk4", 4.0, 2L}}) {
    const double coarse = pair_error(integrator, steps), fine = pair_error(integrator, 2 * steps);
    INFO(integrator << ": errors " << coarse << " and " << fine);
    CHECK(std::log2(coarse / fine) == Approx(order).margin(0.25));
  }
}

TEST_CASE("integrated state: a conserved total stays so, checkpoints resume it to the same bits",
          "[integrated]") {
  const Registry reg = with_exchange();
  const ModelEntry& entry = *reg.find_model("exchange");
  for (const std::string integrator : {"leapfrog", "rk4"}) {
    INFO(integrator);
    // The integrator as an override, which the checkpoint keeps with the scene's text.
    const Scene s =
        parse_scene(entry.testing.scene, "exchange.toml",
                    {"simulation.model=\"exchange\"", "simulation.integrator=\"" + integrator + "\""}, reg);
    Simulation whole = make_simulation(s, reg, make_particles(s));
    auto total = [](const Simulation& sim) {
      const ParticleSet& p = sim.particles();
      double sum = 0.0, size = 0.0;
      for (float q : p.column(p.find_column("heat"))) sum += q, size += std::abs(q);
      return std::pair{sum, size};
    };
    const auto [before, size] = total(whole);
    for (int k = 0; k < 20; ++k) whole.step(s.dt);
    // Each step's rates sum to 4.4e-9 of their magnitudes (the conformance check's measure), and the
    // values' own rounding adds 6e-8 of them a step: 20 steps stay well within 1e-5.
    CHECK(std::abs(total(whole).first - before) < 1e-5 * size);

    Simulation first = make_simulation(s, reg, make_particles(s));
    for (int k = 0; k < 10; ++k) first.step(s.dt);
    const std::string path = test::temp_file("integrated_" + integrator + ".ckpt", "");
    write_checkpoint(path, s, first);
    Resumed resumed = read_checkpoint(path, reg, false);
    for (int k = 0; k < 10; ++k) resumed.sim.step(s.dt);
    const ParticleSet &a = whole.particles(), &b = resumed.sim.particles();
    REQUIRE(b.integrated().size() == 1);
    const auto qa = a.column(a.integrated()[0].value), qb = b.column(b.integrated()[0].value);
    CHECK(std::equal(qa.begin(), qa.end(), qb.begin()));
    CHECK(std::equal(a.x.begin(), a.x.end(), b.x.begin()));
  }
}

TEST_CASE("forcelab check covers integrated state: bitwise, and a declared conserved total", "[integrated]") {
  auto status = [](const Registry& reg, const std::string& check) {
    for (const auto& r : run_conformance("exchange", reg, {}))
      if (r.name == check) return r.status;
    FAIL("no check " << check);
    return Status::skipped;
  };
  const Registry reg = with_exchange();
  CHECK(status(reg, "conserved totals") == Status::passed);
  CHECK(status(reg, "threads") == Status::passed);
  CHECK(status(reg, "simd targets") == Status::passed);
  // A production term (s > 0) breaks the claim, and the check says so.
  Registry leaky = builtin_registry();
  ModelEntry e = exchange_entry();
  e.testing.scene += "[exchange]\ns = 1.0\n";
  leaky.add(e);
  CHECK(status(leaky, "conserved totals") == Status::failed);
}
