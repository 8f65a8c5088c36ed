// The integrators forcelab ships, added to a registry by name. None takes parameters.
#include <memory>

#include "core/registry.h"
#include "integrators/explicit_euler.h"
#include "integrators/leapfrog.h"
#include "integrators/rk4.h"
#include "integrators/symplectic_euler.h"

namespace forcelab {

namespace {
template <class Method>
IntegratorEntry entry(const char* description) {
  return {std::string(Method::kName), description, {}, [](const ParamValues&) {
            return std::make_unique<Method>();
          }};
}
}  // namespace

void add_builtin_integrators(Registry& registry) {
  registry.add(entry<ExplicitEuler>("forward Euler, order 1, 1 evaluation per step; energy grows"));
  registry.add(
      entry<SymplecticEuler>("semi-implicit Euler (kick then drift), order 1, symplectic, 1 evaluation"));
  registry.add(entry<Leapfrog>("velocity Verlet, kick-drift-kick, order 2, symplectic, 1 evaluation"));
  registry.add(entry<Rk4>("classic Runge-Kutta, order 4, 4 evaluations per step"));
}

}  // namespace forcelab
