// The conformance suite (validation/conformance.h) on every model forcelab ships: each check passes, and
// none is skipped but those of what a model has not: each offers a reference evaluation, spring_mass a
// potential energy, and none declares a conserved total (wcsph's densities are integrated state, but the
// continuity equation keeps the volume integral of the density, not the sum of the particles' densities).
#include <catch2/catch.hpp>

#include "core/registry.h"
#include "validation/conformance.h"

using namespace forcelab;

namespace {
void conforms(const std::string& model, bool has_potential) {
  const Registry reg = builtin_registry();
  const auto results = run_conformance(model, reg);
  CHECK(results.size() == 11);
  for (const auto& r : results) {
    INFO(model << ": " << r.name << ": " << r.detail);
    if ((r.name == "energy gradient" && !has_potential) || r.name == "conserved totals")
      CHECK(r.status == CheckResult::Status::skipped);
    else
      CHECK(r.status == CheckResult::Status::passed);
  }
}
}  // namespace

TEST_CASE("conformance: spring_mass passes every check", "[models][conformance]") {
  conforms("spring_mass", true);
}

TEST_CASE("conformance: sph passes every check (it has no potential energy to differentiate)",
          "[models][conformance]") {
  conforms("sph", false);
}

TEST_CASE("conformance: wcsph passes every check (no potential energy, no conserved total of its density)",
          "[models][conformance]") {
  conforms("wcsph", false);
}
