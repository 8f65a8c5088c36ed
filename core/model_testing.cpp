#include "core/model_testing.h"

#include <fmt/core.h>

namespace forcelab {

std::string free_block_scene(int count, double spacing, const std::string& lattice, double jitter,
                             double dt) {
  const double room = 4.0 * spacing, side = (count + 8) * spacing;
  return fmt::format(R"([simulation]
dt = {:.17g}
steps = 100
[domain]
min = [0, 0, 0]
max = [{:.17g}, {:.17g}, {:.17g}]
gravity = [0, 0, 0]
[walls]
enabled = false
[[block]]
min = [{:.17g}, {:.17g}, {:.17g}]
count = [{}, {}, {}]
spacing = {:.17g}
lattice = "{}"
jitter = {:.17g}
)",
                     dt, side, side, side, room, room, room, count, count, count, spacing, lattice, jitter);
}

}  // namespace forcelab
