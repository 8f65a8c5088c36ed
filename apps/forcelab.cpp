// forcelab: the command line over the models it ships (apps/cli.h).
#include "apps/cli.h"

int main(int argc, char** argv) {
  return forcelab::cli_main(argc, argv, forcelab::builtin_registry());
}
