// The models forcelab ships, added to a registry by name.
#include <memory>

#include "core/registry.h"
#include "models/sph.h"
#include "models/spring_mass.h"

namespace forcelab {

namespace {
template <class Model>
ModelEntry entry(const char* description) {
  return {std::string(Model::kName), description, Model::parameters(),
          [](const ParamValues& v) { return std::make_unique<Model>(v); }};
}
}  // namespace

void add_builtin_models(Registry& registry) {
  registry.add(entry<SpringMass>("single-pass spring-mass contact model (the seed's spring-force pass)"));
  registry.add(
      entry<Sph>("two-pass SPH water: density and pressure, then pressure and viscosity (Algorithm 12)"));
}

}  // namespace forcelab
