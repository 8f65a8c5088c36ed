// The SIMD targets: every target this CPU runs gives the same bits as the scalar one, and the command line
// picks and reports them.
#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sstream>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/registry.h"
#include "engine/simd.h"
#include "helpers.h"

using namespace forcelab;

namespace {

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("simd: every target gives byte-identical dumps: dam break, 40 steps, every model and integrator",
          "[simd][cli]") {
  const std::vector<std::string> targets = available_simd_targets();
  INFO("targets: " << targets.size());
  REQUIRE(!targets.empty());
#if defined(__x86_64__) && !defined(HWY_COMPILE_ONLY_STATIC)
  CHECK(targets.back() == "scalar");
  CHECK(targets.size() >= 2);  // every x86-64 CPU of the last 15 years runs SSE4 at least
#endif
  const Registry reg = builtin_registry();
  const std::string scene = test::source_path("scenes/validation/dam_break.toml");
  for (const auto& model : reg.models())
    for (const auto& integrator : reg.integrators()) {
      // A run that the guard stops (exit 3: explicit Euler on the contact springs) writes its last good
      // state: that too must be the same on every target, and stop at the same step.
      std::string reference, reference_err;
      int reference_code = -1;
      for (auto t = targets.rbegin(); t != targets.rend(); ++t) {  // scalar (the last) first
        INFO("model " << model.name << ", integrator " << integrator.name << ", target " << *t);
        const std::string dump =
            test::temp_file("simd_" + model.name + "_" + integrator.name + "_" + *t + ".csv", "");
        const auto r =
            test::run_forcelab("--simd " + *t + " run " + scene + " --model " + model.name +
                               " --integrator " + integrator.name + " --steps 40 --threads 2 --dump " + dump);
        INFO("stderr: " << r.err);
        REQUIRE((r.exit_code == 0 || r.exit_code == 3));
        if (r.exit_code == 0) CHECK(r.out.find("simd " + *t) != std::string::npos);  // the summary names it
        const std::string text = file_text(dump);
        REQUIRE(text.size() > 1000);
        if (reference.empty()) {
          reference = text, reference_err = r.err, reference_code = r.exit_code;
        } else {
          CHECK(r.exit_code == reference_code);
          CHECK(r.err == reference_err);
          CHECK(text == reference);
        }
      }
    }
}

TEST_CASE("simd: --simd takes only a target this build and CPU run, --version names them", "[simd][cli]") {
  const auto bad = test::run_forcelab("--simd avx1024 list");
  CHECK(bad.exit_code == 2);
  CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
  CHECK(bad.err.find("avx1024") != std::string::npos);
  CHECK(bad.err.find("available: ") != std::string::npos);
  CHECK(bad.err.find("scalar") != std::string::npos);

  const auto version = test::run_forcelab("--simd scalar --version");
  CHECK(version.exit_code == 0);
  CHECK(version.out.find("simd target chosen: scalar") != std::string::npos);
  std::ostringstream compiled;
  for (const auto& t : compiled_simd_targets()) compiled << (compiled.tellp() > 0 ? ", " : "") << t;
  CHECK(version.out.find("simd targets compiled: " + compiled.str()) != std::string::npos);

  const auto best = test::run_forcelab("--version");
  CHECK(best.out.find("simd target chosen: " + available_simd_targets().front()) != std::string::npos);

  const auto none = test::run_forcelab("");
  CHECK(none.exit_code == 2);  // no command: the usage, and bad input
  CHECK(none.err.find("run") != std::string::npos);
}

TEST_CASE("simd: choose_simd_target switches the pair loops' target and back", "[simd]") {
  for (const auto& t : available_simd_targets()) {
    choose_simd_target(t);
    CHECK(chosen_simd_target() == t);
  }
  choose_simd_target("best");
  CHECK(chosen_simd_target() == available_simd_targets().front());
  CHECK_THROWS_AS(choose_simd_target("neon2"), InputError);
}

TEST_CASE("simd: a particle set's columns start at distinct lines of their pages, and keep their values",
          "[simd]") {
  // 65,536 particles: each column 256 KiB, staggered (core/column.h); 20 columns with the extras.
  ParticleSet p(65536);
  for (int k = 0; k < 11; ++k) p.add_column("extra" + std::to_string(k));
  std::vector<const float*> starts = {p.x.data(),  p.y.data(),  p.z.data(),  p.vx.data(), p.vy.data(),
                                      p.vz.data(), p.ax.data(), p.ay.data(), p.az.data()};
  for (int k = 0; k < 11; ++k) starts.push_back(p.column(p.find_column("extra" + std::to_string(k))).data());
  std::vector<std::uintptr_t> lines;
  for (const float* s : starts) {
    const auto a = reinterpret_cast<std::uintptr_t>(s);
    CHECK(a % 64 == 0);
    lines.push_back(a % 4096 / 64);
  }
  std::sort(lines.begin(), lines.end());
  CHECK(std::adjacent_find(lines.begin(), lines.end()) == lines.end());
  // A small column is only aligned; a reorder swaps the buffers and moves the values with them.
  Column small(100, 1.0f);
  CHECK(reinterpret_cast<std::uintptr_t>(small.data()) % 64 == 0);
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = float(i);
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = std::uint32_t(order.size() - 1 - i);
  p.reorder(order);
  CHECK(p.x[0] == float(p.size() - 1));
  CHECK(p.x[p.size() - 1] == 0.0f);
}
