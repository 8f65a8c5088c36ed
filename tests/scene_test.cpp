// Scenes: every shipped scene loads, blocks give the particles they promise, overrides reach their keys.
#include <filesystem>
#include <limits>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "helpers.h"

using namespace forcelab;

TEST_CASE("every shipped scene loads with every model it carries parameters for", "[scene]") {
  const Registry reg = builtin_registry();
  int scenes = 0;
  for (const auto& f : std::filesystem::recursive_directory_iterator(test::source_path("scenes"))) {
    if (f.path().extension() != ".toml") continue;
    INFO(f.path());
    const Scene s = load_scene(f.path().string(), {}, reg);
    CHECK(make_particles(s).size() > 0);
    ++scenes;
  }
  CHECK(scenes >= 3);
}

TEST_CASE("the seed scene holds exactly 524,288 particles with Table 6.2", "[scene]") {
  const Registry reg = builtin_registry();
  const Scene s = load_scene(test::source_path("scenes/seed_water.toml"), {}, reg);
  CHECK(make_particles(s).size() == 524288);
  CHECK(s.model == "sph");
  CHECK(s.dt == 0.0005);
  CHECK(param(s.model_parameters, "particle_mass") == 0.00005);
  CHECK(param(s.model_parameters, "rest_density") == 1000.0);
  CHECK(param(s.model_parameters, "rest_pressure") == 0.0);
  CHECK(param(s.model_parameters, "gas_stiffness") == 1.5);
  CHECK(param(s.model_parameters, "kernel_length") == 0.00641);
  // The same water for the other model: the spring_mass table is there and selectable.
  const Scene spring =
      load_scene(test::source_path("scenes/seed_water.toml"), {"simulation.model=\"spring_mass\""}, reg);
  CHECK(spring.model == "spring_mass");
  CHECK(make_particles(spring).size() == 524288);
}

// At d0 = one spacing exactly, whether a bond of the lattice counted as a contact rested on how its
// coordinates rounded, and more did at the larger coordinates of a larger block. The seed scene's d0 is
// longer by 1.37e-4 of a spacing, 8 times the most that rounding moves a bond below 1 m: every bond is a
// contact, at the benchmarks' smallest block, the seed's own and the largest (the whole floor of the box).
TEST_CASE("the seed scene's spring_mass d0 makes every bond of its lattice a contact", "[scene]") {
  const Registry reg = builtin_registry();
  for (const char* count : {"[32,16,32]", "[128,64,64]", "[256,64,64]"}) {
    INFO(count);
    const Scene s =
        load_scene(test::source_path("scenes/seed_water.toml"),
                   {"simulation.model=\"spring_mass\"", std::string("block.0.count=") + count}, reg);
    const ParticleSet p = make_particles(s);
    const float d0 = 2.0f * float(param(s.model_parameters, "particle_radius")), d02 = d0 * d0;
    const auto& n = s.blocks[0].count;
    const std::size_t stride[3] = {1, std::size_t(n[0]), std::size_t(n[0] * n[1])};
    long bonds = 0, contacts = 0;
    for (long kz = 0; kz < n[2]; ++kz)
      for (long ky = 0; ky < n[1]; ++ky)
        for (long kx = 0; kx < n[0]; ++kx) {
          const std::size_t i = std::size_t((kz * n[1] + ky) * n[0] + kx);
          const bool inside[3] = {kx + 1 < n[0], ky + 1 < n[1], kz + 1 < n[2]};
          for (int axis = 0; axis < 3; ++axis) {
            if (!inside[axis]) continue;
            const std::size_t j = i + stride[axis];
            const float dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
            ++bonds, contacts += dx * dx + dy * dy + dz * dz < d02;
          }
        }
    CHECK(bonds == 3 * n[0] * n[1] * n[2] - n[1] * n[2] - n[0] * n[2] - n[0] * n[1]);
    CHECK(contacts == bonds);
  }
}

TEST_CASE("block lattices: max and count agree, particles sit at half spacings", "[scene]") {
  const Registry reg = builtin_registry();
  const std::string base = R"(
[simulation]
model = "sph"
dt = 0.001
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
)";
  const Scene a = parse_scene(
      base + "[[block]]\nmin = [0.1, 0.2, 0.3]\nmax = [0.4, 0.5, 0.6]\nspacing = 0.1\n", "a", {}, reg);
  const Scene b = parse_scene(base + "[[block]]\nmin = [0.1, 0.2, 0.3]\ncount = [3, 3, 3]\nspacing = 0.1\n",
                              "b", {}, reg);
  REQUIRE(a.blocks.size() == 1);
  CHECK(a.blocks[0].count == std::array<long, 3>{3, 3, 3});  // 0.3 / 0.1 is 2.9999999999999996 in double
  const ParticleSet pa = make_particles(a), pb = make_particles(b);
  CHECK(pa.x == pb.x);
  CHECK(pa.x[0] == Approx(0.15f));
  CHECK(pa.z[pa.size() - 1] == Approx(0.55f));
}

TEST_CASE("block jitter moves each particle by at most jitter spacings, the same way every time", "[scene]") {
  const Registry reg = builtin_registry();
  const std::string base =
      "[simulation]\nmodel = \"sph\"\nintegrator = \"leapfrog\"\ndt = 0.001\nsteps = 1\n"
      "[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n"
      "[[block]]\nmin = [0, 0, 0]\ncount = [4, 4, 4]\nspacing = 0.1\n";
  const ParticleSet lattice = make_particles(parse_scene(base, "a", {}, reg));
  const Scene jittered = parse_scene(base + "jitter = 0.25\n", "b", {}, reg);
  const ParticleSet p = make_particles(jittered), again = make_particles(jittered);
  CHECK(p.x == again.x);
  double largest = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (double d : {p.x[i] - lattice.x[i], p.y[i] - lattice.y[i], p.z[i] - lattice.z[i]})
      largest = std::max(largest, std::abs(d));
  CHECK(largest <= 0.025 + 1e-6);
  CHECK(largest > 0.02);  // of 192 uniform draws, all below 0.8 of the bound has probability 0.8^192 < 1e-18
  CHECK_THROWS_AS(parse_scene(base + "jitter = 0.6\n", "c", {}, reg), InputError);
}

TEST_CASE("overrides set nested keys, array entries and bare strings", "[scene]") {
  const Registry reg = builtin_registry();
  const Scene s = load_scene(test::source_path("scenes/validation/dam_break.toml"),
                             {"sph.gas_stiffness=3", "domain.gravity=[0,0,0]", "walls.enabled=false",
                              "block.0.spacing=0.01", "simulation.integrator=rk4"},
                             reg);
  CHECK(param(s.model_parameters, "gas_stiffness") == 3.0);
  CHECK(s.gravity == Vec3d{0, 0, 0});
  CHECK(s.walls == std::array<bool, 3>{false, false, false});
  CHECK(s.blocks[0].spacing == 0.01);
  CHECK(s.integrator == "rk4");
  CHECK_THROWS_AS(
      load_scene(test::source_path("scenes/validation/dam_break.toml"), {"block.3.spacing=1"}, reg),
      InputError);
}

TEST_CASE("nearest names are suggested by edit distance", "[scene]") {
  CHECK(nearest_name("gas_stifness", {"rest_density", "gas_stiffness", "viscosity"}) == "gas_stiffness");
  CHECK(nearest_name("rk5", {"leapfrog", "rk4"}) == "rk4");
}

TEST_CASE("a scene without grid.skin gets its model's skin, one with it keeps its own", "[scene]") {
  const Registry reg = builtin_registry();
  const std::string path = test::temp_file("skin.toml", test::kSmallScene);
  auto skin_of = [&](const std::string& model, std::vector<std::string> overrides) {
    overrides.push_back("simulation.model=\"" + model + "\"");
    const Scene s = load_scene(path, overrides, reg);
    const Simulation sim = make_simulation(s, reg, make_particles(s));
    return sim.grid().skin() / sim.model().interaction_radius();
  };
  for (const auto& entry : reg.models()) {
    INFO(entry.name);
    const float own = entry.make(defaults_of(entry.parameters))->default_skin();
    CHECK(skin_of(entry.name, {}) == Approx(own));
    CHECK(skin_of(entry.name, {"grid.skin=0.25"}) == Approx(0.25));
    CHECK(skin_of(entry.name, {"grid.skin=0"}) == 0.0f);
  }
  CHECK(skin_of("spring_mass", {}) > 0.0f);  // its contact list's margin (docs/design-notes.md)
}

TEST_CASE("simulation.time ends a run at that simulated time, its last step shortened", "[scene]") {
  const Registry reg = builtin_registry();
  const std::string path = test::temp_file("time.toml", test::kSmallScene);  // dt 0.5 ms, 2 steps
  // Without steps, the time alone ends it: 0.5 + 0.5 + 0.2 ms.
  Scene s = load_scene(path, {"simulation.time=0.0012", "simulation.steps=1000"}, reg);
  s.steps = std::numeric_limits<long>::max();
  Simulation sim = make_simulation(s, reg, make_particles(s));
  std::vector<double> dts;
  while (!run_done(s, sim)) {
    dts.push_back(next_dt(s, sim));
    sim.step(dts.back());
  }
  REQUIRE(dts.size() == 3);
  CHECK(dts[2] == Approx(0.0002));
  CHECK(sim.time() == Approx(0.0012));
  // Whichever comes first: the scene's 2 steps end it before 1.2 ms.
  const Scene both = load_scene(path, {"simulation.time=0.0012"}, reg);
  Simulation two = make_simulation(both, reg, make_particles(both));
  while (!run_done(both, two)) two.step(next_dt(both, two));
  CHECK(two.steps_done() == 2);
  CHECK_THROWS_AS(load_scene(path, {"simulation.time=0"}, reg), InputError);
  CHECK_THROWS_AS(load_scene(path, {"simulation.time=-1"}, reg), InputError);
}

TEST_CASE("the scene parser's every error path names the key and says what is wrong", "[scene]") {
  const Registry reg = builtin_registry();
  const std::string base = test::kSmallScene;
  auto refused = [&](const std::string& text, const std::vector<std::string>& overrides,
                     std::initializer_list<std::string> fragments) {
    test::require_refused(text, overrides, fragments, reg);
  };
  auto without = [&](const std::string& line) {
    std::string t = base;
    const auto at = t.find(line);
    REQUIRE(at != std::string::npos);
    return t.erase(at, line.size());
  };
  refused(without("[simulation]\nmodel = \"sph\"\ndt = 0.0005\nsteps = 2\n"), {},
          {"[simulation]", "missing table"});
  refused(without("[domain]\nmin = [0, 0, 0]\nmax = [0.05, 0.05, 0.05]\n"), {},
          {"[domain]", "missing table"});
  refused(without("model = \"sph\"\n"), {}, {"simulation.model", "missing"});
  refused(without("min = [0, 0, 0]\nmax = [0.05, 0.05, 0.05]\n"), {}, {"domain.min", "missing"});
  refused(base, {"block.0.max=[0.01,0.01,0.01]"}, {"block.0.max", "exactly one of 'max' and 'count'"});
  refused(without("count = [6, 6, 6]\n"), {}, {"block.0.max", "exactly one of 'max' and 'count'"});
  refused(base, {"domain.max=[0.05,0,0.05]"}, {"domain.max", "must exceed domain.min on axis y"});
  refused(base, {"simulation.steps=1.5"}, {"simulation.steps", "expected an integer"});
  refused(base, {"walls.enabled=1"}, {"walls.enabled", "expected true, false or an array of 3"});
  refused(base, {"domain.gravity=5"}, {"domain.gravity", "expected an array of 3 numbers"});
  refused(base, {"domain.gravity=[0,0]"}, {"domain.gravity", "expected an array of 3 numbers"});
  refused(base, {"block.0.count=[6,6]"}, {"block.0.count", "expected an array of 3 integers"});
  refused(base, {"simulation.model=1"}, {"simulation.model", "expected a string"});
  refused(base, {"simulation=3"}, {"simulation", "expected a table"});
  refused(base, {"block=3"}, {"block", "expected [[block]] tables"});
  refused(base, {"block.7.spacing=0.01"}, {"'7' is not an index into block"});
  refused(base, {"simulation..dt=0.01"}, {"empty key segment"});
  refused(base, {"=0.01"}, {"expected KEY=VALUE"});
  refused(base, {"simulation.dt.x=0.01"}, {"'dt' is not a table"});
  // No [[block]]: the scene loads (particles may come from --init), and making its particles says why not.
  const Scene s = parse_scene(without("[[block]]\nmin = [0, 0, 0]\ncount = [6, 6, 6]\nspacing = 0.0036535\n"),
                              "s.toml", {}, reg);
  CHECK_THROWS_WITH(make_particles(s), Catch::Contains("no [[block]]"));
}

TEST_CASE("dt auto: each step is dt_safety times the stable step of the state it starts from", "[scene]") {
  const Registry reg = builtin_registry();
  for (const char* model : {"sph", "spring_mass"}) {
    INFO(model);
    const Scene scene = parse_scene(test::kSmallScene, "auto.toml",
                                    {"simulation.dt=\"auto\"", "simulation.dt_safety=0.25",
                                     std::string("simulation.model=\"") + model + "\""},
                                    reg);
    Simulation sim = make_simulation(scene, reg, make_particles(scene));
    sim.evaluate();
    for (int s = 0; s < 5; ++s) {
      // The model's estimate from a fresh scan of the state (leapfrog leaves its acceleration current).
      const double expected = 0.25 * sim.model().max_stable_dt(sim.particles());
      const double dt = next_dt(scene, sim);
      CHECK(dt == Approx(expected).epsilon(1e-12));
      sim.step(dt);
    }
  }
}
