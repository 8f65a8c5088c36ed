// The command line end to end: what a user sees for good and bad input.
#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/core.h>
#include <catch2/catch.hpp>

#include "core/registry.h"
#include "helpers.h"

using namespace forcelab;

namespace {

const char* kScene = test::kSmallScene;

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// Bad input: exit code 2 and exactly one line on stderr, containing every fragment.
void expect_bad_input(const std::string& args, std::initializer_list<std::string> fragments) {
  INFO("forcelab " << args);
  const auto r = test::run_forcelab(args);
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  for (const auto& f : fragments) CHECK(r.err.find(f) != std::string::npos);
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) row.push_back(f);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_CASE("cli: bad input gives one line naming file, key and value, and exit code 2", "[cli]") {
  const std::string good = test::temp_file("good.toml", kScene);
  expect_bad_input("run /nonexistent/scene.toml", {"/nonexistent/scene.toml", "cannot open"});
  expect_bad_input("run " + test::source_path("scenes"), {"scenes", "cannot read"});
  expect_bad_input("run " + test::temp_file("syntax.toml", "[simulation\nmodel = 1\n"),
                   {"syntax.toml:1:", "TOML syntax error"});
  expect_bad_input("run " + test::temp_file("key.toml", std::string(kScene) + "[sph]\ngas_stifness = 2\n"),
                   {"key.toml", "sph.gas_stifness", "did you mean 'sph.gas_stiffness'"});
  expect_bad_input("run " + test::temp_file("table.toml", std::string(kScene) + "[sphh]\n"),
                   {"sphh", "did you mean 'sph'"});
  expect_bad_input("run " + test::temp_file("type.toml", replaced(kScene, "dt = 0.0005", "dt = \"fast\"")),
                   {"type.toml", "simulation.dt", "fast", "expected a number"});
  expect_bad_input("run " + test::temp_file("dt.toml", replaced(kScene, "dt = 0.0005", "dt = -0.001")),
                   {"dt.toml", "simulation.dt", "-0.001", "out of range"});
  expect_bad_input("run " + good + " --dt 0", {"simulation.dt", "= 0", "command line"});
  expect_bad_input("run " + good + " --set sph.kernel_length=0",
                   {"sph.kernel_length", "= 0", "out of range"});
  expect_bad_input("run " + good + " --set sph.particle_mass=-1",
                   {"sph.particle_mass", "-1", "out of range"});
  expect_bad_input("run " + good + " --model spring_mass --set spring_mass.particle_radius=0",
                   {"spring_mass.particle_radius", "= 0", "out of range"});
  expect_bad_input("run " + good + " --set sph.viscosity=nan", {"sph.viscosity", "nan"});
  expect_bad_input("run " + good + " --set 'block.0.count=[0,6,6]'", {"block.0", "no particles"});
  expect_bad_input(
      "run " + test::temp_file("empty.toml", replaced(kScene, "count = [6, 6, 6]", "max = [0.003, 1, 1]")),
      {"empty.toml", "block.0", "no particles"});
  expect_bad_input("run " + good + " --model sphx", {"simulation.model", "sphx", "unknown model", "'sph'"});
  expect_bad_input("run " + good + " --integrator rk5", {"simulation.integrator", "rk5", "'rk4'"});
  expect_bad_input("run " + good + " --set nonsense", {"nonsense", "KEY=VALUE"});
  expect_bad_input("run " + good + " --init " + test::temp_file("nan.csv", "x,y,z\n0,0,0\n0.01,nan,0\n"),
                   {"nan.csv:3", "y", "nan", "finite number"});
  expect_bad_input("run " + good + " --init " + test::temp_file("header.csv", "x,y\n0,0\n"),
                   {"header.csv:1", "x,y,z"});
  expect_bad_input("run " + good + " --init /nonexistent/init.csv", {"/nonexistent/init.csv"});
  expect_bad_input("run " + good + " --steps -3", {"simulation.steps", "-3"});
  expect_bad_input("run " + good + " --threads 0", {"threads"});
  expect_bad_input("frobnicate", {"frobnicate"});
  // Positive as a double but 0 or infinite as a float (the particles' and models' precision): refused.
  expect_bad_input("run " + good + " --model spring_mass --set spring_mass.particle_mass=1.0e-300",
                   {"spring_mass.particle_mass", "1e-300", "single precision"});
  expect_bad_input("run " + good + " --set sph.gas_stiffness=1e39",
                   {"sph.gas_stiffness", "single precision"});
  expect_bad_input("run " + good + " --set 'domain.gravity=[1e-60,0,0]'",
                   {"domain.gravity", "single precision"});
  // An array holding a NaN, which TOML writes over several lines: still one line.
  expect_bad_input("run " + good + " --set 'domain.gravity=[nan,0,0]'", {"domain.gravity", "nan", "finite"});
  expect_bad_input("run " + good + " --set 'block.0.min=[0,nan,0]'", {"block.0.min", "nan", "finite"});
  // A block far too large for any memory: refused before allocating, naming the count and both sizes.
  expect_bad_input("run " + good + " --set 'block.0.count=[2000,2000,500]'",
                   {"2000000000 particles", "GiB to run", "GiB of memory"});
  // An output folder that cannot be created (its parent is a file), for each command that makes one.
  const std::string blocked = good + "/out";
  expect_bad_input("run " + good + " --steps 1 --vtk " + blocked, {blocked, "cannot create the folder"});
  expect_bad_input("stability --model spring_mass --out " + blocked, {blocked, "cannot create the folder"});
}

TEST_CASE("cli: no subcommand prints the usage and exits 2", "[cli]") {
  const auto r = test::run_forcelab("");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("Usage:") != std::string::npos);
  for (const char* command : {"run", "resume", "sweep", "stability", "list", "check"})
    CHECK(r.err.find(command) != std::string::npos);
}

TEST_CASE("cli: list shows every model and integrator with parameters, defaults and units", "[cli]") {
  const auto r = test::run_forcelab("list");
  REQUIRE(r.exit_code == 0);
  const Registry reg = builtin_registry();
  for (const auto& m : reg.models()) {
    CHECK(r.out.find("model " + m.name + ": " + m.description) != std::string::npos);
    for (const auto& p : m.parameters) {
      INFO(m.name << "." << p.name);
      CHECK(r.out.find("  " + p.name + " ") != std::string::npos);
      CHECK(r.out.find(fmt::format("default {:<10g} {:<9}", p.default_value, p.unit)) != std::string::npos);
    }
  }
  for (const auto& i : reg.integrators())
    CHECK(r.out.find("integrator " + i.name + ": ") != std::string::npos);
}

TEST_CASE("cli: --steps 0 --dump writes the model's output for the initial state, in id order", "[cli]") {
  const std::string scene = test::temp_file("dump.toml", kScene);
  const std::string dump = test::temp_file("dump.csv", "");
  const auto r =
      test::run_forcelab("run " + scene + " --steps 0 --set 'domain.gravity=[0,0,0]' --dump " + dump);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_csv(dump);
  REQUIRE(rows.size() == 1 + 216);
  CHECK(rows[0] == std::vector<std::string>{"id", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az",
                                            "density", "pressure", "kind"});
  for (std::size_t i = 1; i < rows.size(); ++i) CHECK(std::stoul(rows[i][0]) == i - 1);
  // The corner particle of the block sees fewer neighbours than the centre: lower density, tension pulls it
  // in.
  CHECK(std::stod(rows[1][10]) < std::stod(rows[1 + 2 * 36 + 2 * 6 + 2][10]));
  CHECK(std::stod(rows[1][7]) > 0.0);
  CHECK(std::stod(rows[1][1]) == Approx(0.0036535 / 2));
}

TEST_CASE("cli: --init, --diagnostics and the run summary", "[cli]") {
  const std::string scene = test::temp_file("init.toml", kScene);
  const std::string init =
      test::temp_file("init.csv", "x,y,z,vx,vy,vz\n0.01,0.01,0.01,1,0,0\n0.012,0.01,0.01,-1,0,0\n");
  const std::string diag = test::temp_file("diag.csv", "");
  const auto r = test::run_forcelab("run " + scene + " --init " + init +
                                    " --steps 3 --set 'domain.gravity=[0,0,0]' " + "--diagnostics " + diag);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("3 steps of 2 particles") != std::string::npos);
  for (const char* phase : {"grid", "sph.density", "sph.force", "integrate"})
    CHECK(r.out.find(phase) != std::string::npos);
  const auto rows = read_csv(diag);
  REQUIRE(rows.size() == 1 + 4);  // header, the initial state, 3 steps
  CHECK(rows[0].size() == 11);
  CHECK(rows[0][0] == "step");
  CHECK(rows[0][2] == "dt");
  CHECK(rows[0][10] == "max_density");
  // 2 particles of 5e-5 kg at 1 m/s: E = 5e-5 J, momentum 0
  CHECK(std::stod(rows[1][3]) == Approx(5e-5).epsilon(1e-6));
  CHECK(std::abs(std::stod(rows[1][4])) < 1e-12);
  CHECK(std::stod(rows[4][1]) == Approx(3 * 0.0005));
  CHECK(std::stod(rows[4][2]) == 0.0005);
}

TEST_CASE("forcelab run: dt = \"auto\" takes dt_safety of the stable step every step, and says so", "[cli]") {
  const std::string scene =
      test::temp_file("auto.toml", replaced(kScene, "dt = 0.0005", "dt = \"auto\"\ndt_safety = 0.25"));
  const std::string diag = test::temp_file("auto_diag.csv", "");
  const auto r = test::run_forcelab("run " + scene + " --steps 5 --diagnostics " + diag);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_csv(diag);
  REQUIRE(rows.size() == 1 + 6);
  double time = 0.0;
  for (std::size_t k = 2; k < rows.size(); ++k) {
    const double dt = std::stod(rows[k][2]);
    // sph's CFL step at rest is 0.15 h / sqrt(k_gas) = 0.785 ms; the force and viscous limits are smaller
    CHECK(dt > 0.0);
    CHECK(dt <= 0.25 * 0.786e-3);
    time += dt;
    // dt is written with 9 significant digits (time with 17): each is off by up to 5e-9 of itself, so their
    // sum by up to 5e-9 of the time (1e-9 passed only while the rounding happened to cancel).
    CHECK(std::stod(rows[k][1]) == Approx(time).epsilon(5e-9));
  }
  expect_bad_input("run " + scene + " --set simulation.dt=soon", {"simulation.dt", "soon", "auto"});
}
