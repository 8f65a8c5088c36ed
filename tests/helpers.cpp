#include "helpers.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>

#include <omp.h>

#include "core/error.h"
#include "core/scene.h"
#include "engine/simd.h"
#include "engine/simulation.h"

namespace forcelab::test {

void require_same_bits_everywhere(const Scene& scene, const Registry& registry,
                                  const ParticleSet* particles) {
  const int threads = omp_get_max_threads();
  std::vector<float> reference;
  for (const auto& target : available_simd_targets())
    for (int t : {1, 2, 3}) {
      INFO("model " << scene.model << ", target " << target << ", " << t << " threads");
      choose_simd_target(target);
      omp_set_num_threads(t);
      Simulation sim = make_simulation(scene, registry, particles ? *particles : make_particles(scene));
      run_to_end(scene, sim, [](double) { return true; });
      const ParticleSet& p = sim.particles();
      std::vector<float> state;
      const auto order = p.index_by_id();
      for (const auto* c : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz})
        for (std::uint32_t i : order) state.push_back((*c)[i]);
      if (reference.empty())
        reference = state;
      else
        CHECK(std::memcmp(state.data(), reference.data(), state.size() * sizeof(float)) == 0);
    }
  choose_simd_target("best");
  omp_set_num_threads(threads);
}

void require_refused(const std::string& text, const std::vector<std::string>& overrides,
                     std::initializer_list<std::string> fragments, const Registry& registry) {
  INFO(text << "\n--set " << (overrides.empty() ? std::string() : overrides.front()));
  try {
    parse_scene(text, "s.toml", overrides, registry);
    FAIL("accepted");
  } catch (const InputError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find('\n') == std::string::npos);
    for (const auto& f : fragments) CHECK(m.find(f) != std::string::npos);
  }
}

namespace {
std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("forcelab_tests_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}
}  // namespace

std::string temp_file(const std::string& name, const std::string& text) {
  const auto path = temp_dir() / name;
  std::ofstream(path) << text;
  return path.string();
}

CommandResult run_forcelab(const std::string& args) {
  static int counter = 0;
  const std::string base = (temp_dir() / ("cmd" + std::to_string(++counter))).string();
  // `timeout` turns a hang into a failure (exit 124) instead of a stuck test run.
  const std::string command = "timeout 60 " + std::string(FORCELAB_EXE) + " " + args + " >" + base +
                              ".out 2>" + base + ".err </dev/null";
  const int status = std::system(command.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, read_all(base + ".err"), read_all(base + ".out")};
}

}  // namespace forcelab::test
