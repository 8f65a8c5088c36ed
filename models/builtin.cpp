// The models forcelab ships, in the order `forcelab list` shows them.
#include "core/registry.h"
#include "models/sph.h"
#include "models/spring_mass.h"
#include "models/wcsph.h"

namespace forcelab {

void add_builtin_models(Registry& registry) {
  registry.add(spring_mass_entry());
  registry.add(sph_entry());
  registry.add(wcsph_entry());
}

}  // namespace forcelab
