// A plug-in built for another plug-in ABI: the host must refuse it before calling anything else in it.
#include "core/plugin.h"

extern "C" __attribute__((visibility("default"))) int forcelab_plugin_abi() {
  return forcelab::kPluginAbi + 1;
}
extern "C" __attribute__((visibility("default"))) void forcelab_plugin_register(forcelab::Registry&) {}
