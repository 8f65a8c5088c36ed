#include "core/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>

#include <fmt/core.h>

#include "core/error.h"

namespace forcelab {

void load_plugin(const std::string& path, Registry& registry) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(fmt::format("--plugin {}: no such file", path));
  // A path without a slash would be searched for in the library path: ./name is the file meant.
  const std::string open_path = path.find('/') == std::string::npos ? "./" + path : path;
  // Never closed: the models it makes run code and hold vtables that live in it.
  void* library = dlopen(open_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) throw InputError(fmt::format("--plugin {}: cannot load it: {}", path, dlerror()));
  const auto abi = reinterpret_cast<int (*)()>(dlsym(library, "forcelab_plugin_abi"));
  const auto add = reinterpret_cast<void (*)(Registry&)>(dlsym(library, "forcelab_plugin_register"));
  if (!abi || !add)
    throw InputError(
        fmt::format("--plugin {}: not a forcelab plug-in (it defines no FORCELAB_PLUGIN entry point)", path));
  if (abi() != kPluginAbi)
    throw InputError(
        fmt::format("--plugin {}: built for plug-in ABI {}, this forcelab has ABI {}; rebuild it "
                    "against this forcelab",
                    path, abi(), kPluginAbi));
  Registry added;
  add(added);
  try {
    Registry merged = registry;
    for (const auto& m : added.models()) merged.add(m);
    for (const auto& i : added.integrators()) merged.add(i);
    registry = std::move(merged);
  } catch (const InputError& e) {
    throw InputError(fmt::format("--plugin {}: {}", path, e.what()));
  }
}

void load_plugins(const std::vector<std::string>& paths, Registry& registry) {
  if (const char* env = std::getenv("FORCELAB_PLUGINS")) {
    const std::string list = env;
    for (std::size_t begin = 0; begin <= list.size();) {
      const std::size_t end = std::min(list.find(':', begin), list.size());
      if (end > begin) load_plugin(list.substr(begin, end - begin), registry);
      begin = end + 1;
    }
  }
  for (const auto& p : paths) load_plugin(p, registry);
}

}  // namespace forcelab
