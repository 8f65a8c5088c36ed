// wcsph: a layer of water at rest on a floor of boundary particles holds its hydrostatic pressure, and
// starts in balance.
#include <algorithm>
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "core/registry.h"
#include "core/scene.h"
#include "engine/probes.h"
#include "engine/simulation.h"
#include "helpers.h"

using namespace forcelab;

TEST_CASE("wcsph: a layer on a floor of boundary particles holds rho0 g d from its hydrostatic start",
          "[wcsph]") {
  const Registry reg = builtin_registry();
  // 20 spacings deep on a floor of boundary particles, periodic across: rho0 g d at every depth d.
  const Scene scene = load_scene(test::source_path("tests/data/wcsph_layer.toml"), {}, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  const double surface = 20 * 0.0036535, g = 9.81, rho0 = 1000.0;
  double start = 0.0, worst = 0.0, late = 0.0;
  auto deviation = [&] {
    const auto v = measure_probes(sim, scene.probes);
    double e = 0.0;
    for (std::size_t k = 0; k < scene.probes.size(); ++k)
      e = std::max(e, std::abs(v[6 * k] / (rho0 * g * (surface - scene.probes[k].at[2])) - 1.0));
    return e;
  };
  start = deviation();
  run_to_end(scene, sim, [&](double) {
    if (sim.steps_done() % 100 == 0) {
      const double e = deviation();
      worst = std::max(worst, e);
      if (sim.time() > 0.3) late = std::max(late, e);
    }
    return true;
  });
  INFO("start " << start << ", worst " << worst << ", after 0.3 s " << late);
  // Tait's density for rho0 g d at each particle's depth, interpolated at the probes in float: the start
  // is exact to a few parts in 1e4 (measured 0 at these probes). Then the discrete pressure gradient of
  // the layers next to the floor and the surface, which no density makes exactly rho0 g, sets it ringing
  // at the sound's period: measured 5.2% at most (in its first steps), 0.84% after 0.3 s, sampled every 100
  // steps.
  // A layer that starts at rho0 falls into its compression and rings at 15-28%.
  CHECK(start < 1e-3);
  CHECK(worst < 0.06);
  CHECK(late < 0.03);
  CHECK(sim.time() == Approx(0.5));
}
