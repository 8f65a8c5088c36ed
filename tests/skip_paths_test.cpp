// Work a scene does not need is skipped by a separate code path (a template instantiation chosen once per
// evaluation, or no loop at all). Each skip must change no result: it is checked against the general path
// in the limit where the skipped term vanishes.
#include <cstring>

#include <catch2/catch.hpp>

#include "core/registry.h"
#include "core/simulation.h"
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
  }
}

// (Zero gravity skips a loop that would add 0 to every acceleration, which is exact: nothing to compare.)
TEST_CASE("disabled walls change nothing where they would not act", "[skip]") {
  External with_walls = box_of("sph");
  with_walls.walls = true;
  with_walls.wall_stiffness = 1e6f;
  with_walls.wall_damping = 100.0f;
  const External without = box_of("sph");
  CHECK(same(run("sph", {}, with_walls), run("sph", {}, without)));
}
