#pragma once
// The seed scene (scenes/seed_water.toml) at the benchmark's particle counts: the block shrinks or grows
// inside the same box, at the same spacing.
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/scene.h"

namespace forcelab::bench {

inline const std::vector<long>& particle_counts() {
  static const std::vector<long> counts = {16384, 65536, 262144, 524288, 1048576};
  return counts;
}

// Block shape (x, y, z particles) for a count; 128 x 64 x 64 is the seed scene itself.
inline std::array<int, 3> block_shape(long n) {
  switch (n) {
    case 16384:
      return {32, 16, 32};
    case 65536:
      return {64, 16, 64};
    case 262144:
      return {128, 32, 64};
    case 524288:
      return {128, 64, 64};
    case 1048576:
      return {256, 64, 64};  // the box's whole floor
    default:
      throw std::invalid_argument("no block shape for " + std::to_string(n) + " particles");
  }
}

// The models the benchmarks run: forcelab's, and the plug-ins of FORCELAB_PLUGINS and --plugin (added by
// main before the benchmarks are registered).
inline Registry& registry() {
  static Registry r = builtin_registry();
  return r;
}

inline Scene seed_scene(const std::string& model, long n, std::vector<std::string> overrides = {}) {
  const auto s = block_shape(n);
  overrides.push_back("simulation.model=\"" + model + "\"");
  overrides.push_back("block.0.count=[" + std::to_string(s[0]) + "," + std::to_string(s[1]) + "," +
                      std::to_string(s[2]) + "]");
  return load_scene(std::string(FORCELAB_SOURCE_DIR) + "/scenes/seed_water.toml", overrides, registry());
}

// The seed scene's block at the same count in a tank of boundary particles in place of the penalty walls:
// the box's floor and sides (3 layers outward from the seed's box, open at the top), the domain grown to
// hold them. A model's passes over the boundary run on it.
inline Scene seed_tank_scene(const std::string& model, long n) {
  const Scene seed = seed_scene(model, n);
  const double pad = 3 * seed.blocks[0].spacing;  // the tank's 3 layers
  const Vec3d &lo = seed.domain_min, &hi = seed.domain_max;
  return seed_scene(
      model, n,
      {fmt::format("domain.min=[{:.9g},{:.9g},{:.9g}]", lo[0] - pad, lo[1] - pad, lo[2] - pad),
       fmt::format("domain.max=[{:.9g},{:.9g},{:.9g}]", hi[0] + pad, hi[1] + pad, hi[2]),
       "walls.enabled=false",
       fmt::format("box=[{{min=[{:.9g},{:.9g},{:.9g}],max=[{:.9g},{:.9g},{:.9g}],spacing={:.9g},"
                   "hollow=true,open=[\"z+\"]}}]",
                   lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], seed.blocks[0].spacing)});
}

}  // namespace forcelab::bench
