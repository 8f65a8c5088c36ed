// wcsph: a layer of water at rest on a floor of boundary particles holds its hydrostatic pressure, and
// starts in balance; particle shifting evens out a disordered block and leaves its free surface in place.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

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
  const Scene scene = load_scene(test::source_path("scenes/validation/layer.wcsph.toml"), {}, reg);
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
  const Scene scene = load_scene(test::source_path("scenes/validation/layer.wcsph.toml"),
                                 {"wcsph.wall_extrapolation=1"}, reg);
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

namespace {

// After a few steps, the fluid's accelerations against the model's double reference (which sums the
// walls' terms over every pair, where the model gathers them cell by cell), and the same bits on every
// thread count and SIMD target.
void check_against_reference(const Scene& scene, const Registry& reg) {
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
    const double got[3] = {p.ax[i] - scene.gravity[0], p.ay[i] - scene.gravity[1],
                           p.az[i] - scene.gravity[2]};
    for (int k = 0; k < 3; ++k)
      scale = std::max(scale, std::abs(a[i][k])), diff = std::max(diff, std::abs(got[k] - a[i][k]));
  }
  // Float against double over the same terms. Under gravity each particle's pressure terms, a few tens of
  // Pa each, cancel to about g: measured 1.6e-4 of the largest acceleration on the layer (1.5e-4 with the
  // dynamic boundary condition's walls) and 2.5e-4 in the tank, above the conformance check's 1e-4 for a
  // free block; 5e-4 bounds it, where a term lost or doubled at the walls moves a fluid particle's
  // acceleration by order 1 of it (measured: the tank's cells not kept fluid first, 1.06).
  INFO("scale " << scale << ", largest difference " << diff);
  REQUIRE(scale > 0.0);
  CHECK(diff <= 5e-4 * scale);
  test::require_same_bits_everywhere(scene, reg);
}

}  // namespace

TEST_CASE("wcsph: with extrapolated walls the passes equal the double reference, the same bits everywhere",
          "[wcsph]") {
  const Registry reg = builtin_registry();
  SECTION("a layer on a floor, periodic across") {
    const std::vector<std::string> overrides = {"wcsph.wall_extrapolation=1", "block.0.jitter=0.2",
                                                "simulation.time=0.002"};
    check_against_reference(
        load_scene(test::source_path("scenes/validation/layer.wcsph.toml"), overrides, reg), reg);
  }
  SECTION("a block in a tank, its floor numbered first") {
    // The floor's ids before the fluid's, the sides' after: the grid still keeps each cell's fluid first.
    // The floor is 2 layers thick, so that its cells hold the fluid's lowest layer too.
    const std::string text = R"(
[simulation]
model = "wcsph"
integrator = "leapfrog"
dt = "auto"
time = 0.002
[domain]
min = [-0.012, -0.012, -0.012]
max = [0.042, 0.042, 0.06]
gravity = [0.0, 0.0, -9.81]
[walls]
enabled = false
[[block]]
min = [-0.0109605, -0.0109605, -0.007307]
count = [14, 14, 2]
spacing = 0.0036535
kind = "boundary"
[[block]]
min = [0.0, 0.0, 0.0]
count = [8, 8, 10]
spacing = 0.0036535
jitter = 0.2
[[box]]
min = [0.0, 0.0, 0.0]
max = [0.029228, 0.029228, 0.043842]
spacing = 0.0036535
hollow = true
open = ["z-", "z+"]
)";
    const Scene scene = parse_scene(text, "tank", {}, reg);
    const ParticleSet made = make_particles(scene);
    REQUIRE(made.id[0] == 0);
    REQUIRE(made.kind(0) == Kind::kBoundary);
    check_against_reference(scene, reg);
    // Gravity off the z axis: the x and y terms of the hydrostatic difference and of the walls' sums.
    const Scene tilted = parse_scene(text, "tank", {"domain.gravity=[1.5,-1.0,-9.6]"}, reg);
    REQUIRE(tilted.gravity[0] == 1.5);
    check_against_reference(tilted, reg);
  }
}

namespace {

// A jittered block of water moving at 1 m/s in zero gravity: periodic on every axis (no surface), or
// across x and y only (free surfaces at its top and bottom).
Scene shifting_block(const Registry& reg, bool surface, std::vector<std::string> overrides) {
  const std::string text =
      fmt::format(R"(
[simulation]
model = "wcsph"
integrator = "leapfrog"
dt = 1.0e-5
steps = 1000
[domain]
min = [0.0, 0.0, {z0}]
max = [0.043842, 0.043842, {z1}]
gravity = [0.0, 0.0, 0.0]
periodic = [true, true, {periodic}]
[walls]
enabled = false
[[block]]
min = [0.0, 0.0, 0.0]
count = [12, 12, {nz}]
spacing = 0.0036535
jitter = 0.3
velocity = [1.0, 0.0, 0.0]
)",
                  fmt::arg("z0", surface ? -0.02 : 0.0), fmt::arg("z1", surface ? 0.05 : 0.043842),
                  fmt::arg("periodic", surface ? "false" : "true"), fmt::arg("nz", surface ? 6 : 12));
  return parse_scene(text, "shifting block", overrides, reg);
}

// The spread of C_i = sum_j V_j W_ij (V_j = dp^3) over the particles, by every pair in the periodic box
// (minimum image on x and y, and on z where periodic): 0 on a lattice.
double concentration_spread(const ParticleSet& p, bool periodic_z) {
  const double dp = 0.0036535, h = 1.3 * dp, L = 12 * dp;
  const double scale = dp * dp * dp * 21.0 / (16.0 * std::numbers::pi * h * h * h);
  std::vector<double> c(p.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      double d[3] = {double(p.x[j]) - p.x[i], double(p.y[j]) - p.y[i], double(p.z[j]) - p.z[i]};
      for (int a = 0; a < (periodic_z ? 3 : 2); ++a) d[a] -= L * std::round(d[a] / L);
      const double q = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / h,
                   t = std::max(1.0 - 0.5 * q, 0.0);
      c[i] += scale * t * t * t * t * (2.0 * q + 1.0);
    }
  double mean = 0.0, square = 0.0;
  for (double v : c) mean += v / double(c.size());
  for (double v : c) square += (v - mean) * (v - mean) / double(c.size());
  return std::sqrt(square) / mean;
}

}  // namespace

TEST_CASE("wcsph: shifting evens a jittered block out, the same bits everywhere", "[wcsph]") {
  const Registry reg = builtin_registry();
  auto spread_after = [&](const std::string& shifting) {
    const Scene scene = shifting_block(reg, false, {"wcsph.shifting=" + shifting});
    Simulation sim = make_simulation(scene, reg, make_particles(scene));
    const double before = concentration_spread(sim.particles(), true);
    for (long s = 0; s < scene.steps; ++s) sim.step(scene.dt);
    return std::pair{before, concentration_spread(sim.particles(), true)};
  };
  const auto [start, without] = spread_after("0");
  const auto [same_start, with] = spread_after("2");
  INFO("spread of C: " << start << " at the start, " << without << " without shifting, " << with << " with");
  // 1,000 steps of 10 us at 1 m/s: measured 0.0672 at the start, 0.0672 without shifting (the block moves
  // as one), 0.0044 with A = 2. Half is far from both; a shift of the wrong sign would grow it.
  CHECK(same_start == start);
  CHECK(with < 0.5 * without);
  test::require_same_bits_everywhere(shifting_block(reg, false, {"wcsph.shifting=2", "simulation.steps=50"}),
                                     reg);
}

TEST_CASE("wcsph: shifting leaves a free surface where it is", "[wcsph]") {
  const Registry reg = builtin_registry();
  auto extent_after = [&](const std::vector<std::string>& overrides) {
    const Scene scene = shifting_block(reg, true, overrides);
    Simulation sim = make_simulation(scene, reg, make_particles(scene));
    for (long s = 0; s < scene.steps; ++s) sim.step(scene.dt);
    const ParticleSet& p = sim.particles();
    const auto [lo, hi] = std::minmax_element(p.z.begin(), p.z.begin() + std::ptrdiff_t(p.size()));
    return double(*hi - *lo);
  };
  const double without = extent_after({"wcsph.shifting=0"}), with = extent_after({"wcsph.shifting=2"}),
               blind = extent_after({"wcsph.shifting=2", "wcsph.shifting_surface=0"});
  INFO("the block's height: " << without << " m without shifting, " << with << " with, " << blind
                              << " with the surface's threshold at 0");
  // Measured: 0.02042 m both without shifting and with it (the surface particles' div r stays under 2.75,
  // so none of them moves), 0.02975 m with the threshold at 0 (the surfaces pushed out by 2.6 spacings).
  // A tenth of a spacing, the most a particle moves in one step, tells them apart.
  CHECK(std::abs(with - without) < 0.1 * 0.0036535);
  CHECK(blind - without > 0.1 * 0.0036535);
}

TEST_CASE("wcsph: no density falls below the pressure floor's", "[wcsph]") {
  const Registry reg = builtin_registry();
  // A free block in zero gravity whose particles move out from its centre at 10 m/s per m: its densities
  // fall by the continuity equation wherever nothing holds them.
  auto least_density = [&](const std::string& floor) {
    const Scene scene = parse_scene(R"(
[simulation]
model = "wcsph"
integrator = "leapfrog"
dt = 1.0e-5
steps = 300
[domain]
min = [-0.02, -0.02, -0.02]
max = [0.05, 0.05, 0.05]
gravity = [0.0, 0.0, 0.0]
[walls]
enabled = false
[[block]]
min = [0.0, 0.0, 0.0]
count = [8, 8, 8]
spacing = 0.0036535
)",
                                    "expanding block", {"wcsph.pressure_floor=" + floor}, reg);
    ParticleSet p = make_particles(scene);
    const float centre = 3.5f * 0.0036535f;
    for (std::size_t i = 0; i < p.size(); ++i)
      p.vx[i] = 10.0f * (p.x[i] - centre), p.vy[i] = 10.0f * (p.y[i] - centre),
      p.vz[i] = 10.0f * (p.z[i] - centre);
    Simulation sim = make_simulation(scene, reg, std::move(p));
    for (long s = 0; s < scene.steps; ++s) sim.step(scene.dt);
    const auto rho = sim.particles().column(sim.particles().find_column("density"));
    return double(*std::min_element(rho.begin(), rho.begin() + std::ptrdiff_t(sim.particles().size())));
  };
  const double held = least_density("0"), tension = least_density("-1e9");
  INFO("least density: " << held << " at a floor of 0, " << tension << " with Tait's tension");
  // At a floor of 0 a particle may go below rho0 by one step's fall at most, rho0 div v dt = 0.3 kg/m^3
  // (measured 1000 exactly; 921 when the continuity equation runs on unchecked). Tait's tension stops the
  // expansion after a fall of 1.7 kg/m^3 (measured 998.3), so the two tell the floor apart.
  CHECK(held > 999.7);
  CHECK(tension < 999.7);
}
