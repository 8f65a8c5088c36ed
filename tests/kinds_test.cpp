// Particle kinds: walls and obstacles of boundary particles ([[box]], [[block]] kind), held in place by
// every integrator, seen by the kernels, and refused by a model that does not take them.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "core/csv_io.h"
#include "core/error.h"
#include "core/plugin.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "helpers.h"

namespace forcelab {
ModelEntry kind_count_entry();  // tests/test_models.cpp
}

using namespace forcelab;

namespace {

// A tank of 10 x 4 x 10 cells of 2 mm (its inside [0, 0.02] x [0, 0.008] x [0, 0.02]), open at the top,
// holding a 5 x 4 x 5 block of water on its floor; sph with the dam break's stiffness and a pressure floor.
const std::string kTank = R"(
[simulation]
model = "sph"
dt = 0.00005
steps = 400
[domain]
min = [-0.006, -0.006, -0.006]
max = [0.026, 0.014, 0.03]
[walls]
enabled = false
[[block]]
min = [0, 0, 0]
count = [5, 4, 5]
spacing = 0.002
[[box]]
min = [0, 0, 0]
max = [0.02, 0.008, 0.02]
spacing = 0.002
hollow = true
open = ["z+"]
[sph]
particle_mass = 0.000008
kernel_length = 0.003509
gas_stiffness = 96
pressure_floor = 0
)";

Scene tank(const std::vector<std::string>& overrides = {}, const Registry& registry = builtin_registry()) {
  return parse_scene(kTank, "tank.toml", overrides, registry);
}

}  // namespace

TEST_CASE("a hollow [[box]] is its layers outside [min, max] but for its open faces; a solid one fills it",
          "[kinds][scene]") {
  // sph's h = 3.509 mm over 2 mm spacing: 2 layers by default.
  const ParticleSet p = make_particles(tank());
  REQUIRE(p.kinds() != ParticleSet::npos);
  long fluid = 0, boundary = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool inside = p.x[i] > 0 && p.x[i] < 0.02f && p.y[i] > 0 && p.y[i] < 0.008f && p.z[i] > 0;
    if (p.kind(i) == Kind::kFluid) {
      ++fluid;
      CHECK(inside);
      continue;
    }
    ++boundary;
    CHECK_FALSE(inside);
    CHECK(p.x[i] > -0.004f);  // within the 2 layers
    CHECK(p.x[i] < 0.024f);
    CHECK(p.z[i] > -0.004f);
    CHECK(p.z[i] < 0.02f);  // the top is open: the side walls end at max z
  }
  CHECK(fluid == 100);
  CHECK(boundary == 14L * 8 * 12 - 10L * 4 * 10);  // the outer lattice (z from -2 to 10) less the inside
  CHECK(make_particles(tank({"box.0.layers=3"})).size() == 100 + 16 * 10 * 13 - 400);
  // A solid box: its cells alone (here an obstacle standing on the block's right).
  const Scene solid =
      tank({"box.0.hollow=false", "box.0.open=[]", "box.0.min=[0.01,0,0]", "box.0.max=[0.016,0.008,0.004]"});
  CHECK(make_particles(solid).size() == 100 + 3 * 4 * 2);
  // Without boundary particles, no kind column: the seed's runs are unchanged.
  CHECK(make_particles(parse_scene(test::kSmallScene, "s.toml", {}, builtin_registry())).kinds() ==
        ParticleSet::npos);
}

TEST_CASE("bad boxes and kinds are refused with one line naming the key", "[kinds][scene]") {
  auto refused = [](const std::vector<std::string>& overrides, const std::string& fragment) {
    test::require_refused(kTank, overrides, {fragment}, builtin_registry());
  };
  refused({"box.0.max=[0.021,0.008,0.02]"}, "along x, max - min must be a positive whole number");
  refused({"box.0.hollow=false"}, "box.0.open");
  refused({"box.0.open=[\"top\"]"}, "expected faces among");
  refused({"box.0.layers=0"}, "box.0.layers");
  refused({"box.0.colour=1"}, "box.0.colour");
  refused({"block.0.kind=\"wall\""}, "block.0.kind");
  refused({"box.0.spacing=1e-7", "box.0.max=[0.02,0.008,0.02]"},
          "box.0: the box holds more than 2^31 particles");
  refused({"block.0.kind=\"boundary\"", "block.0.velocity=[1,0,0]"}, "block.0.velocity");
  // The tank's floor moved up into the water; a solid box on top of it.
  refused({"box.0.min=[0,0,0.004]", "box.0.max=[0.02,0.008,0.024]"}, "box.0: overlaps block.0");
  refused({"box.0.hollow=false", "box.0.open=[]", "box.0.max=[0.004,0.004,0.004]"},
          "box.0: overlaps block.0");
}

TEST_CASE("boundary particles never move, under every integrator, and the tank holds its water", "[kinds]") {
  const Registry reg = builtin_registry();
  for (const char* integrator : {"leapfrog", "symplectic_euler", "explicit_euler", "rk4"}) {
    INFO(integrator);
    const Scene scene =
        tank({std::string("simulation.integrator=\"") + integrator + "\"",
              std::string("simulation.steps=") + (std::string(integrator) == "rk4" ? "100" : "400")});
    Simulation sim = make_simulation(scene, reg, make_particles(scene));
    const ParticleSet start = sim.particles();
    for (long s = 0; s < scene.steps; ++s) sim.step(scene.dt);
    const ParticleSet& p = sim.particles();
    const auto at = p.index_by_id(), was = start.index_by_id();
    double lowest = 1.0;
    for (std::uint32_t id = 0; id < p.size(); ++id) {
      const std::uint32_t i = at[id], j = was[id];
      if (p.kind(i) == Kind::kFluid) {
        lowest = std::min(lowest, double(p.z[i]));
        continue;
      }
      REQUIRE(p.x[i] == start.x[j]);
      REQUIRE(p.y[i] == start.y[j]);
      REQUIRE(p.z[i] == start.z[j]);
      REQUIRE(p.vx[i] == 0.0f);
      REQUIRE(p.vz[i] == 0.0f);
    }
    CHECK(lowest > 0.0);  // no water below the floor's inner face
  }
}

TEST_CASE("a kernel sees both particles' kinds", "[kinds]") {
  // kind_count's kernel sums kind_i + kind_j over each particle's neighbours within its default radius, 1 cm:
  // for a fluid particle, its number of boundary neighbours (the boundary particles' own sums are zeroed:
  // held).
  Registry reg = builtin_registry();
  reg.add(kind_count_entry());
  const Scene scene = tank({"simulation.model=\"kind_count\""}, reg);
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  const float r2 = 0.01f * 0.01f;
  long fluid_near_wall = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind(i) != Kind::kFluid) {
      REQUIRE(p.ax[i] == 0.0f);
      continue;
    }
    long count = 0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const float dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
      count += j != i && dx * dx + dy * dy + dz * dz < r2 && p.kind(j) == Kind::kBoundary;
    }
    REQUIRE(p.ax[i] == float(count));
    fluid_near_wall += count > 0;
  }
  CHECK(fluid_near_wall > 50);  // the test has something to count
}

TEST_CASE("a model that does not take boundary particles refuses them with one line", "[kinds]") {
  // broken_spring's model takes fluid alone; the test plug-in is loaded as forcelab loads it.
  Registry reg = builtin_registry();
  load_plugin(FORCELAB_TEST_PLUGIN, reg);
  const Scene scene = tank({"simulation.model=\"broken_spring\""}, reg);
  CHECK_THROWS_WITH(make_simulation(scene, reg, make_particles(scene)),
                    Catch::Contains("model broken_spring does not take boundary particles"));
}

TEST_CASE("dumps carry the kind", "[kinds]") {
  const Scene scene = tank({"simulation.steps=1"});
  Simulation sim = make_simulation(scene, builtin_registry(), make_particles(scene));
  sim.step(scene.dt);
  const std::string path = test::temp_file("kinds_dump.csv", "");
  write_state_csv(path, sim.particles());
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  CHECK(header.ends_with(",kind"));
  long boundary = 0;
  while (std::getline(in, row)) boundary += row.ends_with(",1");
  CHECK(boundary == long(sim.particles().size()) - 100);
}

TEST_CASE("a boundary particle of twice the mass acts as two boundary particles at one place", "[kinds]") {
  const Registry reg = builtin_registry();
  // The tank at rest, one evaluation: its fluid's densities and accelerations, with the floor and walls of
  // mass 2M, against the same tank with each boundary particle doubled at its place, mass M. The twins
  // meet each other at r = 0 (sph's r floor: no pressure between them), and their density is that of one
  // particle of 2M, so the two sums hold the same terms, added in another order.
  const Scene heavy = tank({"kinds.boundary_mass=0.000016"}), light = tank();
  ParticleSet twins = make_particles(light);
  {
    const std::size_t n = twins.size(), kinds = twins.kinds();
    std::vector<std::uint32_t> boundary;
    for (std::uint32_t i = 0; i < n; ++i)
      if (twins.kind(i) == Kind::kBoundary) boundary.push_back(i);
    ParticleSet both(n + boundary.size());
    const std::size_t k = both.add_column(ParticleSet::kKindColumn);
    for (std::size_t i = 0; i < both.size(); ++i) {
      const std::uint32_t from = i < n ? std::uint32_t(i) : boundary[i - n];
      both.x[i] = twins.x[from], both.y[i] = twins.y[from], both.z[i] = twins.z[from];
      both.column(k)[i] = twins.column(kinds)[from];
    }
    twins = std::move(both);
  }
  Simulation a = make_simulation(heavy, reg, make_particles(heavy)), b = make_simulation(light, reg, twins);
  Simulation plain = make_simulation(light, reg, make_particles(light));
  a.evaluate(), b.evaluate(), plain.evaluate();
  const ParticleSet &pa = a.particles(), &pb = b.particles(), &pp = plain.particles();
  const auto ia = pa.index_by_id(), ib = pb.index_by_id(), ip = pp.index_by_id();
  const auto da = pa.column(pa.find_column("density")), db = pb.column(pb.find_column("density")),
             dp = pp.column(pp.find_column("density"));
  double scale = 0.0, diff = 0.0, density_diff = 0.0, heavier = 0.0;
  for (std::uint32_t id = 0; id < 100; ++id) {  // the fluid: the first block's ids
    const std::uint32_t i = ia[id], j = ib[id], k = ip[id];
    REQUIRE(pa.kind(i) == Kind::kFluid);
    const double ga[3] = {pa.ax[i], pa.ay[i], pa.az[i]}, gb[3] = {pb.ax[j], pb.ay[j], pb.az[j]};
    for (int c = 0; c < 3; ++c)
      scale = std::max(scale, std::abs(ga[c])), diff = std::max(diff, std::abs(ga[c] - gb[c]));
    density_diff = std::max(density_diff, std::abs(double(da[i]) - db[j]) / db[j]);
    heavier = std::max(heavier, (double(da[i]) - dp[k]) / dp[k]);
  }
  // Float sums of the same terms in another order: a few roundings per term (1e-6 of the density, 1e-4 of
  // the largest acceleration after the pressure's cancellation, as the conformance check's reference
  // bound; measured 2e-7 and 4e-7), while the heavier walls raise the densities next to them (by up to 39%).
  CHECK(density_diff < 1e-5);
  CHECK(diff <= 1e-4 * scale);
  CHECK(heavier > 0.01);
  // The engine's weighted passes against the double-precision reference (which has no gravity), and the
  // same bits everywhere.
  const Scene weightless = tank({"kinds.boundary_mass=0.000016", "domain.gravity=[0,0,0]"});
  Simulation w = make_simulation(weightless, reg, make_particles(weightless));
  w.evaluate();
  const ParticleSet& pw = w.particles();
  const auto reference = w.model().reference_accelerations(pw, w.grid());
  double reference_diff = 0.0, reference_scale = 0.0;
  for (std::size_t i = 0; i < pw.size(); ++i) {
    if (pw.kind(i) != Kind::kFluid) continue;  // held: their accelerations are set to 0
    const double g[3] = {pw.ax[i], pw.ay[i], pw.az[i]};
    for (int c = 0; c < 3; ++c)
      reference_scale = std::max(reference_scale, std::abs(reference[i][c])),
      reference_diff = std::max(reference_diff, std::abs(g[c] - reference[i][c]));
  }
  CHECK(reference_diff <= 1e-4 * reference_scale);
  test::require_same_bits_everywhere(tank({"kinds.boundary_mass=0.000016", "simulation.steps=20"}), reg);
}

TEST_CASE("a boundary mass is refused by a model with one mass, and must be positive", "[kinds][scene]") {
  const Registry reg = builtin_registry();
  test::require_refused(kTank, {"kinds.boundary_mass=0"}, {"kinds.boundary_mass", "out of range"}, reg);
  test::require_refused(kTank, {"kinds.mass=1"}, {"kinds.mass", "unknown key"}, reg);
  const Scene springs = tank({"simulation.model=\"spring_mass\"", "kinds.boundary_mass=0.001"});
  CHECK_THROWS_WITH(make_simulation(springs, reg, make_particles(springs)),
                    Catch::Contains("kinds.boundary_mass") && Catch::Contains("spring_mass"));
  // Its own mass is no other mass.
  const Scene same = tank({"simulation.model=\"spring_mass\"", "kinds.boundary_mass=0.00005"});
  CHECK_NOTHROW(make_simulation(same, reg, make_particles(same)));
}
