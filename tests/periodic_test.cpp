// Periodic boundaries (domain.periodic): the grid wraps and hands out minimum-image offsets, every pass
// meets each pair across a face once, and the determinism holds on every thread count and SIMD target.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/plugin.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "grid/uniform_grid.h"
#include "helpers.h"

using namespace forcelab;

namespace {

using Pair = std::pair<std::uint32_t, std::uint32_t>;  // (id_i, id_j)

// Every ordered pair i != j closer than the radius by its minimum image, by the grid's float expression.
std::set<Pair> brute_force(const ParticleSet& p, const Periodic& w, float radius) {
  std::set<Pair> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      const float dx = w.image(p.x[j] - p.x[i], 0), dy = w.image(p.y[j] - p.y[i], 1),
                  dz = w.image(p.z[j] - p.z[i], 2);
      if (i != j && dx * dx + dy * dy + dz * dz < radius * radius) out.insert({p.id[i], p.id[j]});
    }
  return out;
}

// A registry with the Lennard-Jones example loaded.
Registry with_lennard_jones() {
  Registry r = builtin_registry();
  load_plugin(FORCELAB_LJ_PLUGIN, r);
  return r;
}

// A spring lattice filling a periodic cube of 8 x 8 x 8 cells of 2^-8 m (3.9 mm), every contact (d0 = 4.3 mm)
// compressed by 10%. Spacings of a power of 2 put every particle of a lattice, and the box's faces, on exact
// floats, so that an offset between two particles is exact too.
const std::string kSpringLattice = R"(
[simulation]
model = "spring_mass"
dt = 0.00002
steps = 300
[domain]
min = [0, 0, 0]
max = [0.03125, 0.03125, 0.03125]
gravity = [0, 0, 0]
periodic = true
[[block]]
min = [0, 0, 0]
count = [8, 8, 8]
spacing = 0.00390625
[spring_mass]
particle_radius = 0.00215
)";

// The example's face-centred cubic lattice at the potential's minimum (nearest neighbours 2^(1/6) sigma
// apart), 7 x 7 x 7 cells of 2^-8 m (1372 particles) filling a periodic cube.
const std::string kLennardJones = R"(
[simulation]
model = "lennard_jones"
dt = 0.00005
steps = 300
[domain]
min = [0, 0, 0]
max = [0.02734375, 0.02734375, 0.02734375]
gravity = [0, 0, 0]
periodic = true
[[block]]
min = [0, 0, 0]
count = [7, 7, 7]
spacing = 0.00390625
lattice = "fcc"
[lennard_jones]
sigma = 0.00246076
)";

// sph water in a channel periodic along x, walls across y and z, under gravity: the block pass with a
// wrapped x (sph's rows are split in 3) and the layer schedule on walled z.
const std::string kSphChannel = R"(
[simulation]
model = "sph"
dt = 0.0002
steps = 30
[domain]
min = [0, 0, 0]
max = [0.0365, 0.022, 0.03]
periodic = [true, false, false]
[[block]]
min = [0, 0, 0]
count = [10, 6, 6]
spacing = 0.00365
jitter = 0.1
)";

Simulation simulation(const std::string& text, const std::vector<std::string>& overrides, const Registry& reg,
                      ParticleSet* particles = nullptr) {
  const Scene s = parse_scene(text, "periodic.toml", overrides, reg);
  return make_simulation(s, reg, particles ? std::move(*particles) : make_particles(s));
}

// Random velocities of up to vmax on every axis, from a fixed seed, less their mean: the total momentum 0.
void stir(ParticleSet& p, float vmax) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-vmax, vmax);
  for (auto* v : {&p.vx, &p.vy, &p.vz}) {
    double mean = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) (*v)[i] = u(rng), mean += (*v)[i];
    mean /= double(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) (*v)[i] -= float(mean);
  }
}

std::array<double, 3> momentum(const ParticleSet& p, double mass) {
  std::array<double, 3> m{};
  for (std::size_t i = 0; i < p.size(); ++i) m[0] += p.vx[i], m[1] += p.vy[i], m[2] += p.vz[i];
  for (double& c : m) c *= mass;
  return m;
}

}  // namespace

TEST_CASE("periodic: the grid meets every pair within reach across the faces, once from one side",
          "[periodic][grid]") {
  const float radius = 0.08f;
  for (const std::array<bool, 3> axes : {std::array<bool, 3>{true, false, false},
                                         {false, true, false},
                                         {false, false, true},
                                         {true, false, true},
                                         {true, true, true}})
    for (int split : {1, 3})
      for (float skin : {0.0f, 0.01f}) {
        INFO("periodic " << axes[0] << axes[1] << axes[2] << ", split " << split << ", skin " << skin);
        // Particles up to 0.05 past each face: the build brings those on a periodic axis back in.
        ParticleSet p = test::random_cloud(2500, -0.05f, 1.05f, 0.0f, 3);
        UniformGrid g({0, 0, 0}, {1, 1, 1}, radius, skin, split, axes);
        g.build(p);
        const Periodic& w = g.periodic();
        for (int a = 0; a < 3; ++a)
          for (std::size_t i = 0; axes[a] && i < p.size(); ++i)
            REQUIRE((p.position()[a][i] >= 0.0f && p.position()[a][i] < 1.0f));
        const std::set<Pair> expected = brute_force(p, w, radius);
        std::set<Pair> found;
        for (std::uint32_t i = 0; i < p.size(); ++i)
          g.for_each_neighbour(p, i, radius * radius, [&](std::uint32_t j, float, float, float, float) {
            if (j != i) found.insert({p.id[i], p.id[j]});
          });
        CHECK(found == expected);
        // The forward ranges: each pair within the radius met exactly once, from one of its two particles.
        std::map<Pair, int> met;
        for (int z = 0; z < g.dims()[2]; ++z)
          g.for_each_cell_of_layer(z, [&](std::uint32_t c, std::uint32_t begin, std::uint32_t end) {
            for (std::uint32_t i = begin; i < end; ++i)
              g.for_each_forward_range(c, i + 1, [&](std::uint32_t b, std::uint32_t e) {
                for (std::uint32_t j = b; j < e; ++j) {
                  const float dx = w.image(p.x[j] - p.x[i], 0), dy = w.image(p.y[j] - p.y[i], 1),
                              dz = w.image(p.z[j] - p.z[i], 2);
                  if (dx * dx + dy * dy + dz * dz < radius * radius)
                    ++met[{std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])}];
                }
              });
          });
        CHECK(met.size() * 2 == expected.size());
        CHECK(std::all_of(met.begin(), met.end(), [](const auto& m) { return m.second == 1; }));
        // Enough pairs across the faces that the wrap was exercised: a band of one radius at either face
        // of a periodic axis holds ~16% of the cloud.
        long across = 0;
        for (const auto& [pair, count] : met) {
          const std::uint32_t i = p.index_by_id()[pair.first], j = p.index_by_id()[pair.second];
          for (int a = 0; a < 3; ++a)
            across += axes[a] && std::abs(p.position()[a][j] - p.position()[a][i]) > 0.5f;
        }
        CHECK(across > 100);
      }
}

TEST_CASE("periodic: an axis too short for the interaction radius is refused in one line", "[periodic]") {
  using A = std::array<bool, 3>;
  // 2.5 cells of 0.08 along y, 3.75 along z (3, and an even count is needed: 2), 4.75 of 0.08/3 along x
  // against the 7 of split 3.
  CHECK_THROWS_WITH(
      UniformGrid({0, 0, 0}, {1, 0.2f, 1}, 0.08f, 0.0f, 1, A{false, true, false}),
      Catch::Contains("domain.periodic") && Catch::Contains("along y") && Catch::Contains("at least 0.24"));
  CHECK_THROWS_AS(UniformGrid({0, 0, 0}, {1, 1, 0.3f}, 0.08f, 0.0f, 1, A{false, false, true}), InputError);
  CHECK_THROWS_AS(UniformGrid({0, 0, 0}, {0.15f, 1, 1}, 0.08f, 0.0f, 3, A{true, false, false}), InputError);
  // The skin counts: 3.1 cells of 0.08 hold, 3.1 of 0.088 do not.
  CHECK_NOTHROW(UniformGrid({0, 0, 0}, {1, 0.248f, 1}, 0.08f, 0.0f, 1, A{false, true, false}));
  CHECK_THROWS_AS(UniformGrid({0, 0, 0}, {1, 0.248f, 1}, 0.08f, 0.008f, 1, A{false, true, false}),
                  InputError);
  // Through the command line: exit 2, one line.
  const std::string scene =
      test::temp_file("periodic_short.toml", kSpringLattice + "[walls]\nenabled = false\n");
  const auto r = test::run_forcelab("run " + scene + " --set domain.max=[0.01,0.0264,0.0264]");
  CHECK(r.exit_code == 2);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find("domain.periodic") != std::string::npos);
}

TEST_CASE("periodic: walls on a periodic axis are refused, and the others keep theirs", "[periodic][scene]") {
  const Registry reg = builtin_registry();
  test::require_refused(kSphChannel, {"walls.enabled=true"}, {"walls.enabled", "axis x is periodic"}, reg);
  test::require_refused(kSphChannel, {"walls.enabled=[true,true,true]"}, {"walls.enabled", "periodic"}, reg);
  test::require_refused(kSphChannel, {"domain.periodic=[true,false]"}, {"domain.periodic", "array of 3"},
                        reg);
  const Scene s = parse_scene(kSphChannel, "channel.toml", {}, reg);
  CHECK(s.walls == std::array<bool, 3>{false, true, true});
  CHECK(external_of(s).periodic == std::array<bool, 3>{true, false, false});
}

TEST_CASE("periodic: a perfect lattice filling a periodic box is in equilibrium, and only there",
          "[periodic]") {
  const Registry reg = with_lennard_jones();
  for (const auto* text : {&kSpringLattice, &kLennardJones}) {
    Simulation periodic = simulation(*text, {}, reg);
    Simulation closed = simulation(*text, {"domain.periodic=false", "walls.enabled=false"}, reg);
    periodic.evaluate(), closed.evaluate();
    INFO("model " << periodic.model().name());
    // The largest acceleration of one pair: a particle at a face of the closed box loses its neighbours
    // beyond it, so its acceleration is of that size. In the periodic box every particle sees the same
    // lattice, on exact floats: opposite neighbours' terms are exactly opposite, and their float sum leaves
    // a few roundings of a term (1e-7 of it each), far below 1e-4 of the face's.
    auto largest = [](const ParticleSet& p) {
      double a = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i)
        a = std::max(
            a, std::sqrt(double(p.ax[i]) * p.ax[i] + double(p.ay[i]) * p.ay[i] + double(p.az[i]) * p.az[i]));
      return a;
    };
    const double face = largest(closed.particles());
    REQUIRE(face > 0.0);
    CHECK(largest(periodic.particles()) < 1e-4 * face);
  }
}

TEST_CASE("periodic: the passes equal the double-precision reference over every pair's minimum image",
          "[periodic]") {
  const Registry reg = with_lennard_jones();
  for (const auto& [text, overrides] : std::vector<std::pair<const std::string*, std::vector<std::string>>>{
           {&kSpringLattice, {"block.0.jitter=0.2"}},
           {&kLennardJones, {"block.0.jitter=0.1"}},
           {&kSphChannel, {"domain.gravity=[0,0,0]", "walls.enabled=false"}}}) {
    Simulation sim = simulation(*text, overrides, reg);
    sim.evaluate();
    INFO("model " << sim.model().name());
    const auto a = sim.model().reference_accelerations(sim.particles(), sim.grid());
    REQUIRE(a.size() == sim.particles().size());
    const ParticleSet& p = sim.particles();
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double got[3] = {p.ax[i], p.ay[i], p.az[i]};
      for (int k = 0; k < 3; ++k)
        scale = std::max(scale, std::abs(a[i][k])), diff = std::max(diff, std::abs(got[k] - a[i][k]));
    }
    // The conformance check's bound (validation/conformance.cpp): float against double over the same terms.
    REQUIRE(scale > 0.0);
    CHECK(diff <= 1e-4 * scale);
  }
}

TEST_CASE("periodic: momentum is conserved to round-off, spring lattice and Lennard-Jones", "[periodic]") {
  const Registry reg = with_lennard_jones();
  for (const auto& [text, vmax] :
       std::vector<std::pair<const std::string*, float>>{{&kSpringLattice, 0.05f}, {&kLennardJones, 0.02f}}) {
    const Scene scene = parse_scene(*text, "periodic.toml", {"block.0.jitter=0.1"}, reg);
    ParticleSet p = make_particles(scene);
    stir(p, vmax);
    Simulation sim = make_simulation(scene, reg, std::move(p));
    const double mass = sim.model().particle_mass();
    const auto before = momentum(sim.particles(), mass);
    // Each step changes the total momentum by dt M sum_i a_i, which is 0 for equal and opposite pair terms
    // but for the float sums' round-off. The scale: M sum_i |v_i|, the momenta that cancel in the total.
    // Measured, the same bits on every target and thread count: 7e-8 of it for the springs and 7e-7 for
    // Lennard-Jones over the 300 steps; a pair term that reached one particle only would add M |a| dt per
    // step, some 1e-2 of the scale over the run.
    double scale = 0.0;
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      scale += mass * (std::abs(sim.particles().vx[i]) + std::abs(sim.particles().vy[i]) +
                       std::abs(sim.particles().vz[i]));
    run_to_end(scene, sim, [](double) { return true; });
    const auto after = momentum(sim.particles(), mass);
    double drift = 0.0;
    for (int k = 0; k < 3; ++k) drift = std::max(drift, std::abs(after[k] - before[k]));
    INFO("model " << sim.model().name() << ": drift " << drift / scale << " of M sum |v|");
    CHECK(drift <= 1e-5 * scale);
  }
}

TEST_CASE("periodic: a particle crosses a face and a pair interacts across it", "[periodic]") {
  const Registry reg = builtin_registry();
  const float d0 = 0.0043f, l = 0.03125f, mid = 0.5f * l;
  auto at = [&](std::vector<float> x, float vx, const std::string& skin) {
    ParticleSet p(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) p.x[i] = x[i], p.y[i] = p.z[i] = mid, p.vx[i] = vx;
    return simulation(kSpringLattice, {skin}, reg, &p);
  };
  for (const std::string skin : {"grid.skin=0", "grid.skin=0.2"}) {
    INFO(skin);
    // A pair in contact through the x faces, 0.6 d0 apart through them, and the same pair in the middle.
    Simulation across = at({l - 0.3f * d0, 0.3f * d0}, 0.0f, skin);
    Simulation middle = at({mid - 0.3f * d0, mid + 0.3f * d0}, 0.0f, skin);
    across.evaluate(), middle.evaluate();
    const ParticleSet &a = across.particles(), &m = middle.particles();
    const std::uint32_t upper = a.x[0] > mid ? 0 : 1;  // pushed down along x, away from the other
    CHECK(a.ax[upper] < 0.0f);
    CHECK(a.ax[1 - upper] == -a.ax[upper]);
    CHECK(a.ax[upper] == Approx(std::min(m.ax[0], m.ax[1])).epsilon(1e-4));
    CHECK(a.ay[0] == 0.0f);
    // A lone particle at 1 m/s: 300 steps of 20 us carry it 6 mm, across the upper face after ~65. Each
    // build brings it back into the box; it is where it would be in an endless space, but for whole
    // lengths L (its position ~0.03 m to a few float ulp, 1e-8 m).
    const float x0 = l - 0.3f * d0;
    Simulation lone = at({x0}, 1.0f, skin);
    const Scene scene = parse_scene(kSpringLattice, "lone.toml", {skin}, reg);
    int inside_low = 0;
    run_to_end(scene, lone, [&](double) {
      inside_low += lone.particles().x[0] < mid;
      return true;
    });
    REQUIRE(lone.steps_done() == 300);
    CHECK(inside_low > 200);
    const float x = lone.particles().x[0];
    CHECK(std::abs(lone.grid().periodic().image(x - float(x0 + lone.time()), 0)) < 1e-7f);
    CHECK(x > -0.1f * d0);  // within skin/2 of the box where no build has wrapped it yet
    CHECK(lone.grid().builds() >= 2);
  }
}

TEST_CASE("periodic: the same bits on 1, 2 and 3 threads and every SIMD target", "[periodic][simd]") {
  const Registry reg = with_lennard_jones();
  for (const auto& [text, overrides] : std::vector<std::pair<const std::string*, std::vector<std::string>>>{
           {&kSpringLattice, {"block.0.jitter=0.2", "simulation.steps=40"}},
           {&kLennardJones, {"block.0.jitter=0.1", "simulation.steps=40", "simulation.integrator=rk4"}},
           {&kSphChannel, {}}})
    test::require_same_bits_everywhere(parse_scene(*text, "periodic.toml", overrides, reg), reg);
}
