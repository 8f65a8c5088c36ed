// Work a scene does not need is skipped by a separate code path (a template instantiation chosen once per
// evaluation, or no loop at all). Each skip must change no result: it is checked against the general path
// in the limit where the skipped term vanishes.
#include <cstring>

#include <catch2/catch.hpp>

#include "core/registry.h"
#include "engine/simulation.h"
#include "helpers.h"

using namespace forcelab;

namespace {

// Runs a model on a random cloud a few steps and returns the final particles.
ParticleSet run(const std::string& model, ParamValues values, const External& e, int steps = 3) {
  const Registry reg = builtin_registry();
  const ModelEntry& entry = *reg.find_model(model);
  for (const auto& spec : entry.parameters) values.try_emplace(spec.name, spec.default_value);
  auto m = entry.make(values);
  const float r = m->interaction_radius();
  Simulation sim(test::random_cloud(400, 0.0f, 5.0f * r, 0.05f, 37), std::move(m),
                 reg.find_integrator("leapfrog")->make({}), e);
  for (int s = 0; s < steps; ++s) sim.step(1e-6);
  sim.evaluate();
  return sim.particles();
}

bool same(const ParticleSet& a, const ParticleSet& b) {
  bool equal = a.id == b.id;
  for (auto col : {&ParticleSet::x, &ParticleSet::vx, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    equal = equal && std::memcmp((a.*col).data(), (b.*col).data(), a.size() * sizeof(float)) == 0;
  return equal;
}

External box_of(const std::string& model) {
  const Registry reg = builtin_registry();
  const ModelEntry& entry = *reg.find_model(model);
  const float w = 5.0f * entry.make(defaults_of(entry.parameters))->interaction_radius();
  External e;
  e.box_min = {-w, -w, -w};  // every particle well inside: the walls never act
  e.box_max = {2 * w, 2 * w, 2 * w};
  return e;
}

}  // namespace

TEST_CASE("sph with viscosity 0 (pressure-only pass) equals the general pass as viscosity vanishes",
          "[skip]") {
  // 1e-30 Pa s keeps the viscous instantiation, but its terms (~1e-30 of the pressure terms) are far below
  // half an ulp of every sum, so the results must be bitwise those of the pressure-only pass.
  const External e = box_of("sph");
  CHECK(same(run("sph", {{"viscosity", 0.0}}, e), run("sph", {{"viscosity", 1e-30}}, e)));
  CHECK_FALSE(same(run("sph", {{"viscosity", 0.0}}, e), run("sph", {{"viscosity", 0.1}}, e)));  // it matters
}

TEST_CASE("spring_mass without shear or attraction equals the full contact law as they vanish", "[skip]") {
  const External e = box_of("spring_mass");
  for (const char* term : {"shear", "attraction"}) {
    INFO(term);
    CHECK(same(run("spring_mass", {{term, 0.0}}, e), run("spring_mass", {{term, 1e-30}}, e)));
    // and each term matters: at its default (shear) or at 1 (attraction, 0 by default) the result is another
    const double own = param(defaults_of(builtin_registry().find_model("spring_mass")->parameters), term);
    const double value = own != 0.0 ? own : 1.0;
    CHECK_FALSE(same(run("spring_mass", {{term, 0.0}}, e), run("spring_mass", {{term, value}}, e)));
  }
}

// (Zero gravity skips a loop that would add 0 to every acceleration, which is exact: nothing to compare.)
TEST_CASE("disabled walls change nothing where they would not act", "[skip]") {
  External with_walls = box_of("sph");
  with_walls.walls = {true, true, true};
  with_walls.wall_stiffness = 1e6f;
  with_walls.wall_damping = 100.0f;
  const External without = box_of("sph");
  CHECK(same(run("sph", {}, with_walls), run("sph", {}, without)));
}

TEST_CASE("spring_mass's contact list gives bitwise the accelerations of a pass over the grid's ranges",
          "[skip]") {
  // 1500 particles in a cube of 11 contact diameters: about 5 contacts each, moved by random kicks. At
  // every evaluation a fresh model, which has no list, walks the grid's ranges: both must agree to the bit.
  // Without a skin, kicks of 1e-4 d0 per axis: 1500 x 3 x 0.8 x 1e-4 ~ 0.4 particles cross a cell face per
  // step, so the grid, and with it the list, is kept for some steps and made anew at others. With a skin
  // of 0.3 d0 and kicks of 0.005 d0: the largest move reaches the list's margin/2 (0.05 d0) within a few
  // steps, long before the grid's skin/2, so the list is made anew while the grid is kept. With the default
  // skin, the margin (0.1 d0), and the same kicks, grid and list go stale together, and a list made at a
  // build is kept on the grid's test alone.
  const Registry reg = builtin_registry();
  const ModelEntry& entry = *reg.find_model("spring_mass");
  const ParamValues values = defaults_of(entry.parameters);
  for (const auto& [skin, sigma] :
       {std::pair{0.0f, 1e-4f}, std::pair{0.3f, 0.005f}, std::pair{0.1f, 0.005f}}) {
    INFO("skin " << skin << " d0, kicks " << sigma << " d0");
    auto kept = entry.make(values);
    const float d0 = kept->interaction_radius(), w = 11.0f * d0;
    ParticleSet p = test::random_cloud(1500, 0.0f, w, 0.1f, 21);
    UniformGrid grid({0, 0, 0}, {w, w, w}, d0, skin * d0);
    std::mt19937 rng(22);
    std::normal_distribution<float> kick(0.0f, sigma * d0);
    Profile profile;
    for (int s = 0; s < 40; ++s) {
      grid.update(p);
      kept->compute(p, grid, profile, finish_nothing);
      ParticleSet q = p;
      Profile fresh;
      entry.make(values)->compute(q, grid, fresh, finish_nothing);
      for (auto col : {&ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
        REQUIRE(std::memcmp((p.*col).data(), (q.*col).data(), p.size() * sizeof(float)) == 0);
      for (std::size_t i = 0; i < p.size(); ++i)
        p.x[i] += kick(rng), p.y[i] += kick(rng), p.z[i] += kick(rng);
    }
    long ranges = 0, read = 0;  // passes over the grid's ranges (some of them listing), over the list
    for (const auto& ph : profile.phases()) (ph.name == "spring_mass.contact" ? read : ranges) += ph.calls;
    CHECK(read > 1);
    if (skin == 0.3f)
      CHECK((grid.builds() >= 1 && ranges > grid.builds() + 1));  // and also when particles moved
    else
      CHECK(grid.builds() > 1);  // the list was dropped with the grid, and made again
  }
}
