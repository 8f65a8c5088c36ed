// A shared library that is not a forcelab plug-in: it defines no FORCELAB_PLUGIN entry point.
extern "C" __attribute__((visibility("default"))) int forcelab_something_else() {
  return 1;
}
