// Run-time plug-ins (core/plugin.h) through the command line: a loaded model is listed and checked, a
// broken one fails the check, and every library the loader must refuse is exit 2 with one line naming it.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <catch2/catch.hpp>

#include "helpers.h"

using namespace forcelab;

namespace {

// The test plug-ins sit beside the broken model's.
std::string plugin(const std::string& name) {
  return (std::filesystem::path(FORCELAB_TEST_PLUGIN).parent_path() / ("libtest_plugin_" + name + ".so"))
      .string();
}

void expect_refused(const std::string& args, const std::string& file, const std::string& why) {
  INFO("forcelab " << args);
  const auto r = test::run_forcelab(args);
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find(file) != std::string::npos);
  CHECK(r.err.find(why) != std::string::npos);
}

}  // namespace

TEST_CASE("plugin: a loaded model is listed, and a broken one fails forcelab check", "[plugin][cli]") {
  const std::string broken = plugin("broken_spring");
  const auto listed = test::run_forcelab("--plugin " + broken + " list");
  CHECK(listed.exit_code == 0);
  CHECK(listed.out.find("model broken_spring: ") != std::string::npos);
  CHECK(listed.out.find("model sph: ") != std::string::npos);  // the built-in models stay

  const auto check = test::run_forcelab("--plugin " + broken + " check broken_spring");
  INFO(check.out);
  CHECK(check.exit_code == 1);
  CHECK(check.out.find("FAIL energy gradient") != std::string::npos);
  CHECK(check.out.find("ok   forces sum to zero") !=
        std::string::npos);  // the error keeps the pairs balanced

  // FORCELAB_PLUGINS, paths separated by ':' (an empty entry is ignored).
  ::setenv("FORCELAB_PLUGINS", (":" + broken).c_str(), 1);
  const auto from_env = test::run_forcelab("list");
  ::unsetenv("FORCELAB_PLUGINS");
  CHECK(from_env.out.find("model broken_spring: ") != std::string::npos);
}

TEST_CASE("plugin: an integrator from a plug-in is listed and runs a scene", "[plugin][cli]") {
  const std::string lib = plugin("integrator");
  CHECK(test::run_forcelab("--plugin " + lib + " list").out.find("integrator leapfrog_again: ") !=
        std::string::npos);
  const std::string scene = test::temp_file("plugin_integrator.toml", test::kSmallScene);
  const std::string a = test::temp_file("plugin_a.csv", ""), b = test::temp_file("plugin_b.csv", "");
  REQUIRE(test::run_forcelab("--plugin " + lib + " run " + scene + " --integrator leapfrog_again --dump " + a)
              .exit_code == 0);
  REQUIRE(test::run_forcelab("run " + scene + " --integrator leapfrog --dump " + b).exit_code == 0);
  std::ifstream fa(a), fb(b);
  const std::string da((std::istreambuf_iterator<char>(fa)), {}),
      db((std::istreambuf_iterator<char>(fb)), {});
  CHECK(!da.empty());
  CHECK(da == db);  // the same method under another name: the same bits
}

TEST_CASE("plugin: a library the loader refuses is exit 2 with one line naming it", "[plugin][cli]") {
  expect_refused("--plugin /nonexistent/libmodel.so list", "/nonexistent/libmodel.so", "no such file");
  const std::string text = test::temp_file("not_a_library.so", "not an ELF file\n");
  expect_refused("--plugin " + text + " list", text, "cannot load it");
  expect_refused("--plugin " + plugin("no_entry") + " list", plugin("no_entry"), "not a forcelab plug-in");
  expect_refused("--plugin " + plugin("other_abi") + " list", plugin("other_abi"), "plug-in ABI");
  expect_refused("--plugin " + plugin("clash") + " list", plugin("clash"),
                 "model 'sph' is already registered");
  const std::string broken = plugin("broken_spring");
  expect_refused("--plugin " + broken + " --plugin " + broken + " list", broken,
                 "model 'broken_spring' is already registered");
}
