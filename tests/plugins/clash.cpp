// A plug-in that registers a model under a name forcelab already has (sph): refused, nothing added.
#include "core/plugin.h"
#include "models/sph.h"

FORCELAB_PLUGIN(registry) {
  registry.add(forcelab::sph_entry());
}
