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
  // at the sound's period: measured 4.8% at most (in its first steps), 1.6% after 0.3 s, sampled every 100
  // steps (with the dynamic boundary condition's floor 5.2% and 0.84%).
  // A layer that starts at rho0 falls into its compression and rings at 15-28%.
  CHECK(start < 1e-3);
  CHECK(worst < 0.06);
  CHECK(late < 0.03);
  CHECK(sim.time() == Approx(0.5));
}

TEST_CASE("wcsph: a wall's pressure extrapolated from the fluid is the hydrostatic pressure at the wall",
          "[wcsph]") {
  const Registry reg = builtin_registry();
  // The layer from its hydrostatic start, its fluid at p_f = rho0 g (H - z_f): Adami et al.'s extrapolation
  // p_w = sum_f (p_f + rho0 g (z_f - z_w)) W / sum_f W is rho0 g (H - z_w) exactly, whatever the weights.
  // Float densities put p_f within 0.03 Pa of that (7 B 6e-8): a few parts in 1e4 of the floor's top layers'
  // 90-125 Pa. The dynamic boundary condition's walls start at the same Tait's density, so the check is
  // of the extrapolation's sums, not of the start.
  const Scene scene =
      load_scene(test::source_path("tests/data/wcsph_layer.toml"), {"wcsph.wall_extrapolation=1"}, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  const auto pressure = p.column(p.find_column("pressure"));
  const double dp = 0.0036535, H = 20 * dp, rho0g = 1000.0 * 9.81;
  int checked = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind(i) == Kind::kBoundary && p.z[i] > -2.0 * dp) {  // the two layers within reach of the fluid
      worst = std::max(worst, std::abs(pressure[i] / (rho0g * (H - p.z[i])) - 1.0));
      ++checked;
    }
  INFO("worst relative error " << worst);  // measured 1.5e-5
  CHECK(checked == 2 * 100);
  CHECK(worst < 1e-3);
  // The floor's bottom layer has no fluid in reach (3 spacings off, the kernel's reach 2.6): no pressure.
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind(i) == Kind::kBoundary && p.z[i] < -2.0 * dp) CHECK(pressure[i] == 0.0f);
}

TEST_CASE("wcsph: with extrapolated walls the passes equal the double reference, the same bits everywhere",
          "[wcsph]") {
  const Registry reg = builtin_registry();
  const std::vector<std::string> overrides = {"wcsph.wall_extrapolation=1", "block.0.jitter=0.2",
                                              "simulation.time=0.002"};
  const Scene scene = load_scene(test::source_path("tests/data/wcsph_layer.toml"), overrides, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  run_to_end(scene, sim, [](double) { return true; });
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  const auto a = sim.model().reference_accelerations(p, sim.grid());
  REQUIRE(a.size() == p.size());
  double scale = 0.0, diff = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind(i) != Kind::kFluid) continue;  // held: their accelerations are set to 0
    // The reference is the pairs' alone: gravity taken off (the walls' sums hold it as the model's input)
    const double got[3] = {p.ax[i], p.ay[i], p.az[i] - scene.gravity[2]};
    for (int k = 0; k < 3; ++k)
      scale = std::max(scale, std::abs(a[i][k])), diff = std::max(diff, std::abs(got[k] - a[i][k]));
  }
  // Float against double over the same terms. Under gravity each particle's pressure terms, a few tens of
  // Pa each, cancel to about g: measured 1.6e-4 of the largest acceleration here (1.5e-4 with the dynamic
  // boundary condition's walls), above the conformance check's 1e-4 for a free block; 5e-4 bounds it,
  // where a term lost or doubled at the walls moves a fluid particle's acceleration by order 1 of it.
  INFO("scale " << scale << ", largest difference " << diff);
  REQUIRE(scale > 0.0);
  CHECK(diff <= 5e-4 * scale);
  test::require_same_bits_everywhere(scene, reg);
}
