// The conformance suite (validation/conformance.h) on every model forcelab ships: each check passes, and
// none is skipped but those of what a model has not: both offer a reference evaluation, spring_mass a
// potential energy, and neither has integrated state to conserve.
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
