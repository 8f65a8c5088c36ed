// A plug-in that adds an integrator: leapfrog under another name, which a scene can then select.
#include <memory>

#include "core/plugin.h"
#include "integrators/leapfrog.h"

FORCELAB_PLUGIN(registry) {
  registry.add(forcelab::IntegratorEntry{
      "leapfrog_again", "leapfrog, from a plug-in", {}, [](const forcelab::ParamValues&) {
        return std::make_unique<forcelab::Leapfrog>();
      }});
}
