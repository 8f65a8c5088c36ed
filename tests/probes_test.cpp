// Probes ([[probe]], engine/probes.h): point values interpolated with the model's kernel, the free
// surface's height on a vertical line, their errors, and forcelab run --probes.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/probes.h"
#include "engine/simulation.h"
#include "helpers.h"

using namespace forcelab;

namespace {

// A 10 x 10 x 10 block of the seed's water at rest spacing, its top at z = 0.036535, moving at 0.1 m/s
// along y, in zero gravity; probes at its centre, on its centre line, and outside it.
const std::string kScene = R"(
[simulation]
model = "sph"
dt = 0.0005
steps = 2
[domain]
min = [0, 0, 0]
max = [0.05, 0.05, 0.05]
gravity = [0, 0, 0]
[walls]
enabled = false
[[block]]
min = [0, 0, 0]
count = [10, 10, 10]
spacing = 0.0036535
velocity = [0, 0.1, 0]
[[probe]]
name = "centre"
at = [0.0182675, 0.0182675, 0.0182675]
[[probe]]
name = "line"
kind = "height"
at = [0.0182675, 0.0182675]
[[probe]]
name = "dry"
at = [0.045, 0.045, 0.045]
)";

}  // namespace

TEST_CASE("probes: a point inside the fluid, a height on its surface, a dry point", "[probes]") {
  const Registry reg = builtin_registry();
  const Scene scene = parse_scene(kScene, "probes.toml", {}, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  const std::vector<std::string> names = probe_columns(scene.probes);
  REQUIRE(names.size() == 6 + 1 + 6);
  CHECK(names[0] == "centre.pressure");
  CHECK(names[6] == "line.height");
  const std::vector<double> v = measure_probes(sim, scene.probes);
  // The centre: Shepard's normalisation gives the uniform velocity to rounding, a density between the
  // particles' own, and a fraction near 1 (poly6 summed over the lattice: measured 1.04).
  const ParticleSet& p = sim.particles();
  const auto rho = p.column(p.find_column("density"));
  const auto [lo, hi] = std::minmax_element(rho.begin(), rho.end());
  CHECK(v[1] >= *lo);
  CHECK(v[1] <= *hi);
  CHECK(v[2] == Approx(0.0).margin(1e-9));
  CHECK(v[3] == Approx(0.1).epsilon(1e-6));
  CHECK(v[5] == Approx(1.0).margin(0.05));
  // The free surface: the block's top, 10 spacings up, within a quarter spacing (the samples' own step
  // is a quarter of h = 1.75 spacings; measured 0.12 spacings above it).
  CHECK(std::abs(v[6] - 0.036535) < 0.25 * 0.0036535);
  // A dry point: every field 0.
  for (int k = 7; k < 13; ++k) CHECK(v[std::size_t(k)] == 0.0);
}

TEST_CASE("bad probes are refused with one line; a model without interpolation refuses them", "[probes]") {
  const Registry reg = builtin_registry();
  auto refused = [&](const std::vector<std::string>& overrides, const std::string& fragment) {
    test::require_refused(kScene, overrides, {fragment}, reg);
  };
  refused({"probe.0.at=[0.06,0.01,0.01]"}, "probe.0.at");
  refused({"probe.0.at=[0.01,0.01]"}, "expected [x, y, z]");
  refused({"probe.1.at=[0.01,0.01,0.01]"}, "expected [x, y]");
  refused({"probe.0.floor=0.01"}, "only a height probe has a floor");
  refused({"probe.1.floor=0.06"}, "probe.1.floor");
  refused({"probe.1.name=\"centre\""}, "another probe has this name");
  refused({"probe.0.name=\"a,b\""}, "probe.0.name");
  refused({"probe.0.kind=\"line\""}, "probe.0.kind");
  refused({"probe.0.depth=1"}, "probe.0.depth");
  const Scene springs = parse_scene(kScene, "probes.toml", {"simulation.model=\"spring_mass\""}, reg);
  Simulation sim = make_simulation(springs, reg, make_particles(springs));
  CHECK_THROWS_WITH(require_probes(sim, springs.probes),
                    Catch::Contains("spring_mass offers no interpolation"));
}

TEST_CASE("forcelab run --probes writes a row at step 0 and every --probe-every steps", "[probes][cli]") {
  const std::string scene = test::temp_file("probes.toml", kScene), out = test::temp_file("probes.csv", "");
  const auto r = test::run_forcelab("run " + scene + " --steps 4 --probes " + out + " --probe-every 2");
  REQUIRE(r.exit_code == 0);
  std::ifstream in(out);
  std::string header, row;
  std::getline(in, header);
  CHECK(header.rfind("step,time,centre.pressure,", 0) == 0);
  std::vector<std::string> steps;
  while (std::getline(in, row)) steps.push_back(row.substr(0, row.find(',')));
  CHECK(steps == std::vector<std::string>{"0", "2", "4"});
  const auto none =
      test::run_forcelab("run " + test::temp_file("none.toml", test::kSmallScene) + " --probes " + out);
  CHECK(none.exit_code == 2);
  CHECK(none.err.find("has no [[probe]]") != std::string::npos);
}

TEST_CASE("the tanks of boundary particles run with their probes written", "[probes][scene]") {
  // Lobovsky's tank (sensor 1, the column's height) and SPHERIC Test 2's (H2, H4, P1): three steps each, a
  // row at every step, the heights at the start those of the water's lattice (0.3 m, and 0.54 m at H4: 27
  // layers of 0.02 m fit under the scene's 0.55), within a quarter spacing (measured 0.12 spacings above).
  for (const auto& [scene, columns, height_column, height] :
       {std::tuple{"lobovsky_2014", 9, 8, 0.3}, std::tuple{"spheric_test2", 10, 3, 0.54}}) {
    INFO(scene);
    const std::string out = test::temp_file(std::string(scene) + "_probes.csv", "");
    const auto r =
        test::run_forcelab("run " + test::source_path(std::string("scenes/validation/") + scene + ".toml") +
                           " --steps 3 --probes " + out);
    REQUIRE(r.exit_code == 0);
    std::ifstream in(out);
    std::string line;
    std::vector<std::vector<std::string>> rows;
    while (std::getline(in, line)) {
      rows.emplace_back();
      std::istringstream cells(line);
      for (std::string cell; std::getline(cells, cell, ',');) rows.back().push_back(cell);
    }
    REQUIRE(rows.size() == 1 + 4);
    CHECK(rows[0].size() == std::size_t(columns));
    const double spacing = std::string(scene) == "lobovsky_2014" ? 0.01 : 0.02;
    CHECK(std::abs(std::stod(rows[1][std::size_t(height_column)]) - height) < 0.25 * spacing);
  }
}
