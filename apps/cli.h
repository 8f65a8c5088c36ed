#pragma once
// The forcelab command line as a library function, so that an executable of one's own can add models to a
// registry and run the same CLI over it:
//
//   int main(int argc, char** argv) {
//     forcelab::Registry registry = forcelab::builtin_registry();
//     registry.add(forcelab::model_entry<MyModel>("what it is", MyModel::testing()));
//     return forcelab::cli_main(argc, argv, std::move(registry));
//   }
//
// It loads the plug-ins of FORCELAB_PLUGINS and --plugin into the registry first. Returns the exit code
// (docs/command-line.md).
#include "core/registry.h"

namespace forcelab {

int cli_main(int argc, char** argv, Registry registry);

// The version of this build (git describe at configure time).
const char* version();

}  // namespace forcelab
