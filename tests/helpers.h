#pragma once
// Shared test fixtures: random particle clouds and a way to run the forcelab executable.
#include <cstdint>
#include <initializer_list>
#include <random>
#include <string>
#include <vector>

#include "core/particle_set.h"
#include "core/registry.h"
#include "core/scene.h"
#include "grid/uniform_grid.h"

namespace forcelab::test {

// n particles uniform in [lo, hi]^3 with velocities uniform in [-vmax, vmax]^3, from a fixed seed.
inline ParticleSet random_cloud(std::size_t n, float lo, float hi, float vmax, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(lo, hi), vel(-vmax, vmax);
  ParticleSet p(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = pos(rng), p.y[i] = pos(rng), p.z[i] = pos(rng);
    p.vx[i] = vel(rng), p.vy[i] = vel(rng), p.vz[i] = vel(rng);
  }
  return p;
}

// A 6 x 6 x 6 block of the seed's water (216 particles) in a closed 5 cm box, 2 steps of sph.
inline const char* kSmallScene = R"(
[simulation]
model = "sph"
dt = 0.0005
steps = 2
[domain]
min = [0, 0, 0]
max = [0.05, 0.05, 0.05]
[[block]]
min = [0, 0, 0]
count = [6, 6, 6]
spacing = 0.0036535
)";

struct CommandResult {
  int exit_code;
  std::string err;
  std::string out;
};

// Runs `forcelab ARGS` with a time limit, capturing stdout and stderr.
CommandResult run_forcelab(const std::string& args);

// Writes text to a fresh file in the temporary directory and returns its path.
std::string temp_file(const std::string& name, const std::string& text);

// Requires parse_scene(text, overrides) to throw InputError with one line holding every fragment.
void require_refused(const std::string& text, const std::vector<std::string>& overrides,
                     std::initializer_list<std::string> fragments, const Registry& registry);

// Runs the scene to its end on 1, 2 and 3 threads on every SIMD target this CPU runs, from make_particles or
// from `particles`, and requires the same final state bits (positions and velocities, by id) from each.
void require_same_bits_everywhere(const Scene& scene, const Registry& registry,
                                  const ParticleSet* particles = nullptr);

inline std::string source_path(const std::string& relative) {
  return std::string(FORCELAB_SOURCE_DIR) + "/" + relative;
}

}  // namespace forcelab::test
