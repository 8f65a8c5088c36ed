// The models forcelab ships, added to a registry by name.
#include "core/registry.h"
#include "models/sph.h"
#include "models/spring_mass.h"

namespace forcelab {

void add_builtin_models(Registry& registry) {
  registry.add(model_entry<SpringMass>("single-pass spring-mass contact model (the seed's spring-force pass)",
                                       SpringMass::testing()));
  registry.add(
      model_entry<Sph>("two-pass SPH water: density and pressure, then pressure and viscosity (Algorithm 12)",
                       Sph::testing()));
}

}  // namespace forcelab
