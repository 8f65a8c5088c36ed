#pragma once
// Run-time plug-ins: a shared library that adds models (and integrators) to a registry.
//
// A model written on the engine (engine/model.h) ends with FORCELAB_PLUGIN_MODEL(name, Class), which
// defines the entry point. Any other plug-in defines it with FORCELAB_PLUGIN:
//
//   FORCELAB_PLUGIN(registry) {
//     // kMyTestScene: a small scene of the model (core/model_testing.h)
//     registry.add(forcelab::model_entry<MyModel>("what it is", forcelab::ModelTesting(kMyTestScene)));
//   }
//
// Either exports two C functions: forcelab_plugin_abi(), the plug-in ABI the library was compiled against,
// and forcelab_plugin_register(Registry&). The host loads a library only if its ABI is the host's own
// (kPluginAbi), then lets it register into a scratch registry, and adds those entries to its own only if no
// name clashes, so that a library that fails leaves the registry as it was.
#include <string>

#include "core/registry.h"

namespace forcelab {

// The plug-in ABI: raised whenever a class a plug-in sees (ForceModel, Integrator, ParticleSet,
// UniformGrid, Registry and its entries, the engine's columns) changes its layout or its virtual functions.
inline constexpr int kPluginAbi = 8;

// Loads the shared library at `path` and adds what it registers to `registry`. Throws InputError, one line
// naming the file: no such file, not loadable, no entry point, another ABI, a name already registered.
void load_plugin(const std::string& path, Registry& registry);

// The plug-ins named by the environment variable FORCELAB_PLUGINS (paths separated by ':'), then `paths`.
void load_plugins(const std::vector<std::string>& paths, Registry& registry);

}  // namespace forcelab

#define FORCELAB_PLUGIN(registry)                                                  \
  extern "C" __attribute__((visibility("default"))) int forcelab_plugin_abi() {    \
    return ::forcelab::kPluginAbi;                                                 \
  }                                                                                \
  extern "C" __attribute__((visibility("default"))) void forcelab_plugin_register( \
      ::forcelab::Registry& registry)
