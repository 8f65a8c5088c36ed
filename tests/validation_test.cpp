// The validation cases (validation/cases.cpp) at their scenes' own settings, each against its reference,
// and the sweep's command line. The analytic bounds are derived in each test; the bounds of the fluid cases
// are measured values with the margin stated beside them.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "helpers.h"
#include "validation/sweep.h"
#include "validation/validation.h"

using namespace forcelab;

namespace {

// The case's run of its scene, or of a model's own scene of it (CASE.MODEL.toml) where `model` is given.
CaseResult run_case(const std::string& name, const std::vector<std::string>& overrides = {},
                    const std::string& model = "") {
  const Registry reg = builtin_registry();
  const ValidationCase* c = find_case(name);
  REQUIRE(c);
  const std::string file = model.empty() ? name : name + "." + model;
  const Scene scene = load_scene(test::source_path("scenes/validation/" + file + ".toml"), overrides, reg);
  CaseResult r = c->run(scene, reg);
  REQUIRE(r.failure.empty());
  REQUIRE(r.metrics.size() == c->metrics.size());
  return r;
}

}  // namespace

TEST_CASE("spring pair: contact duration and restitution match the linear spring-dashpot solution",
          "[validation]") {
  // dt = 1e-6 s, w0 dt = 0.0014: leapfrog's errors measured 5e-6 (undamped) and 5e-4 (zeta = 0.283), so
  // 1% leaves a wide margin and still catches a wrong contact law or a wrong reduced mass (factor sqrt 2).
  for (const char* damping : {"0", "0.02"}) {
    INFO("damping " << damping << " kg/s");
    const CaseResult r = run_case("spring_pair", {std::string("spring_mass.damping=") + damping});
    CHECK(r.metrics[0] < 0.01);  // duration
    CHECK(r.metrics[1] < 0.01);  // restitution
  }
}

TEST_CASE("oscillator: every integrator's error after two periods is its analytic leading term",
          "[validation]") {
  // w = 2000 rad/s, w dt = 0.0314, w t = 4 pi. Leading global errors for x'' = -w^2 x over time t:
  //   leapfrog, symplectic Euler (at whole periods): phase lag w t (w dt)^2 / 24;
  //   explicit Euler: amplitude growth (1 + (w dt)^2)^(t / 2 dt) - 1 = exp(w t w dt / 2) - 1;
  //   rk4: w t (w dt)^4 / 120 = 1e-7, below float's resolution of the separation (~1e-6 of the amplitude).
  const double w = 2000.0, dt = 1.5707963e-5, wt = w * 400 * dt, wdt = w * dt;
  CHECK(run_case("oscillator").metrics[0] == Approx(wt * wdt * wdt / 24.0).epsilon(0.1));
  CHECK(run_case("oscillator", {"simulation.integrator=\"symplectic_euler\""}).metrics[0] ==
        Approx(wt * wdt * wdt / 24.0).epsilon(0.1));
  CHECK(run_case("oscillator", {"simulation.integrator=\"explicit_euler\""}).metrics[0] ==
        Approx(std::expm1(wt * wdt / 2.0)).epsilon(0.1));
  CHECK(run_case("oscillator", {"simulation.integrator=\"rk4\""}).metrics[0] < 1e-5);
  // Second order: halving dt (and doubling the steps) quarters leapfrog's error.
  const double half =
      run_case("oscillator", {"simulation.dt=7.8539815e-6", "simulation.steps=800"}).metrics[0];
  CHECK(run_case("oscillator").metrics[0] / half == Approx(4.0).epsilon(0.05));
}

TEST_CASE("hydrostatic column: pressure follows the equation of state's exponential profile",
          "[validation]") {
  // Measured at 1.5 s: pressure 0.039, density 0.010 (the same at half the dt; 0.041 at 2 s and 0.044 at
  // 4 s: the column has settled). The pressure bound is the 5% the profile is to be matched to
  // below the top two layers; a sign or scale error in gravity or the equation of state gives errors of
  // order 1, and the seed's coarser spacing 0.057 (docs/validation.md). The density bound is twice the
  // measured.
  const CaseResult r = run_case("hydrostatic");
  CHECK(r.metrics[0] < 0.05);
  CHECK(r.metrics[1] < 0.02);
}

TEST_CASE("hydrostatic column: wcsph in a tank of boundary particles holds Tait's profile",
          "[validation][wcsph]") {
  // Measured (hydrostatic.wcsph.toml, 0.5 s, Adami's walls): the interior's pressure RMS 0.0050 of the
  // floor's, its density 7e-6; by layers below the top one, the pressure averaged over the second half, the
  // worst layer 0.019 and the worst layer next to the side walls 0.020, both near the surface (with the
  // dynamic boundary condition: 0.0033, 0.026, 0.030). Bounds about 1.4x those: a sign or scale error in
  // gravity, the equation of state, the walls' extrapolation or the hydrostatic start gives errors of order
  // 1. The density bound: Tait's compression is rho0 g d / c0^2 = 1.8e-3 at the floor, so a column left at
  // rho0 would score about 9e-4.
  const CaseResult r = run_case("hydrostatic", {}, "wcsph");
  CHECK(r.metrics[0] < 0.007);
  CHECK(r.metrics[1] < 1e-4);
  CHECK(r.metrics[3] < 0.027);
  CHECK(r.metrics[4] < 0.029);
}

TEST_CASE("dam break: both models' surge fronts against Martin & Moyce", "[validation]") {
  // Measured mean relative front errors over the 7 reference points with T <= 5: sph 0.181, spring_mass
  // 0.267 (RMS over the 10 points up to T = 7.4: 0.177, 0.337). Bounds about 1.4x the measured: a column
  // that stands still (spring_mass without the jitter) scores 0.60, one that explodes more than 1.
  const CaseResult sph = run_case("dam_break");
  CHECK(sph.metrics[0] < 0.25);
  CHECK(sph.metrics[1] < 0.25);
  const CaseResult spring = run_case("dam_break", {"simulation.model=\"spring_mass\""});
  CHECK(spring.metrics[0] < 0.37);
  CHECK(spring.metrics[1] < 0.47);
}

TEST_CASE("dam break: wcsph's front and column in a tank of boundary particles", "[validation][wcsph]") {
  // Measured: the front's mean relative error 0.069 over the points with T <= 5 (ahead of the data), its
  // RMS 0.061, the column's height 0.050 (with the dynamic boundary condition 0.074, 0.061, 0.054); bounds
  // about 1.6x those, as above. The case measures the water
  // alone: counted with its tank, the front stood at the tank's far wall (error 5.9).
  const CaseResult r = run_case("dam_break", {}, "wcsph");
  CHECK(r.metrics[0] < 0.12);
  CHECK(r.metrics[1] < 0.10);
  CHECK(r.metrics[2] < 0.08);
}

TEST_CASE("resting block: interior density and volume hold", "[validation]") {
  // Measured after 0.5 s: interior density error 0.0023, volume drift 0.080 (the surface particles, short
  // of neighbours, read low densities, and the block contracts under their negative pressure).
  const CaseResult r = run_case("resting_block");
  CHECK(r.metrics[0] < 0.01);
  CHECK(r.metrics[1] < 0.12);
}

TEST_CASE("a case refuses a scene it cannot judge", "[validation]") {
  const Registry reg = builtin_registry();
  const Scene scene =
      load_scene(test::source_path("scenes/validation/oscillator.toml"), {"spring_mass.damping=0.01"}, reg);
  CHECK_THROWS_AS(find_case("oscillator")->run(scene, reg), InputError);
  const Scene sph = load_scene(test::source_path("scenes/validation/hydrostatic.toml"),
                               {"simulation.model=\"spring_mass\""}, reg);
  CHECK_THROWS_AS(find_case("hydrostatic")->run(sph, reg), InputError);
}

TEST_CASE("the surge-front reference is read and checked", "[validation]") {
  const auto points =
      read_front_reference(test::source_path("scenes/validation/martin_moyce_1952_surge_front.csv"));
  REQUIRE(points.size() == 15);
  CHECK(points.front().T == 0.832);
  CHECK(points.back().Z == 13.970);
  CHECK_THROWS_AS(read_front_reference(test::temp_file("front_bad.csv", "T,Z\n1,2\n0.5,3\n")), InputError);
  CHECK_THROWS_AS(read_front_reference(test::temp_file("front_header.csv", "t,z\n1,2\n")), InputError);
}

TEST_CASE("every dam-break case reads its own published front", "[validation]") {
  // Martin & Moyce's two columns and Koshizuka & Oka's: each file's points, in T order (read_front_reference
  // checks the order), the largest column's front reaching farthest in T.
  const std::pair<const char*, std::size_t> files[] = {{"martin_moyce_1952_surge_front.csv", 15},
                                                       {"martin_moyce_1952_surge_front_small.csv", 10},
                                                       {"koshizuka_oka_1996_surge_front.csv", 8}};
  for (const auto& [file, count] : files) {
    INFO(file);
    const auto points = read_front_reference(test::source_path(std::string("scenes/validation/") + file));
    CHECK(points.size() == count);
    CHECK(points.front().Z > 1.0);  // the front has left the column's initial width
  }
  for (const char* c : {"dam_break", "dam_break_small", "dam_break_ko"}) CHECK(find_case(c));
  // Martin & Moyce's residual column height (Table 6), falling from the column's initial height.
  const auto height =
      read_reference(test::source_path("scenes/validation/martin_moyce_1952_column_height.csv"), "tau,eta");
  REQUIRE(height.size() == 17);
  for (std::size_t k = 1; k < height.size(); ++k) CHECK(height[k].Z < height[k - 1].Z);
  CHECK(height.front().Z < 1.0);
  CHECK_THROWS_AS(
      read_reference(test::source_path("scenes/validation/martin_moyce_1952_column_height.csv"), "T,Z"),
      InputError);
}

TEST_CASE("the dam break measures the front and the column's height at its seed setting", "[validation]") {
  // The seed's setting at its scene: both series measured, and each error a few tenths at most (measured
  // 0.18 and 0.28: the seed's soft water spreads early and its column sinks).
  const Registry reg = builtin_registry();
  const Scene scene = load_scene(test::source_path("scenes/validation/dam_break.toml"), {}, reg);
  const CaseResult r = find_case("dam_break")->run(scene, reg);
  REQUIRE(r.failure.empty());
  REQUIRE(r.metrics.size() == 3);
  for (double m : r.metrics) {
    CHECK(std::isfinite(m));
    CHECK(m < 0.5);
  }
  CHECK(r.metrics[2] != r.metrics[0]);  // two measured quantities, not one twice
}

TEST_CASE("a sweep run at dt auto covers its scene's simulated time at half the stable step",
          "[validation]") {
  const Registry reg = builtin_registry();
  SweepRun run{"dam_break", "sph", "leapfrog", 1.0, 1.0, {{"gas_stiffness", 96.0}}, true, {}};
  const SweepScene s = sweep_scene(run, test::source_path("scenes/validation"), reg);
  CHECK(s.scene.auto_dt);
  CHECK(s.scene.dt_safety == 0.5);
  REQUIRE(s.scene.end_time);
  CHECK(*s.scene.end_time == Approx(800 * 0.0005));  // the scene's 800 steps of 0.5 ms
  CHECK_FALSE(s.own_setting);
  CHECK(param(s.scene.model_parameters, "gas_stiffness") == 96.0);
  // A scene at dt = "auto" (wcsph's, at dt_safety 0.5): the run at its dt_safety is its own setting, one at
  // another is not.
  SweepRun own{"dam_break", "wcsph", "leapfrog", 1.0, 1.0, {}, true, {}};
  CHECK(sweep_scene(own, test::source_path("scenes/validation"), reg).own_setting);
  own.dt_factor = 0.5;
  CHECK_FALSE(sweep_scene(own, test::source_path("scenes/validation"), reg).own_setting);
}

TEST_CASE("forcelab sweep writes one row per run with every column", "[validation][cli]") {
  const std::string out = test::temp_file("sweep.csv", "");
  const auto r = test::run_forcelab("sweep --case oscillator --own --scenes " +
                                    test::source_path("scenes/validation") + " --out " + out);
  REQUIRE(r.exit_code == 0);
  std::ifstream in(out);
  std::string header, row, extra;
  REQUIRE(std::getline(in, header));
  REQUIRE(std::getline(in, row));
  CHECK_FALSE(std::getline(in, extra));  // --own: the scene's own setting only
  CHECK(header.rfind("case,model,integrator,dt,steps,spacing,stiffness,viscosity,damping,particles,wall_s,"
                     "status,seed,",
                     0) == 0);
  CHECK(header.find("front_error") != std::string::npos);
  CHECK(row.rfind("oscillator,spring_mass,leapfrog,", 0) == 0);
  CHECK(row.find(",ok,1,") != std::string::npos);
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  CHECK(count(row) == count(header));

  const auto bad = test::run_forcelab("sweep --case osclilator --out " + out);
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("did you mean 'oscillator'") != std::string::npos);
  const auto bad_model = test::run_forcelab("sweep --model sfh --out " + out);
  CHECK(bad_model.exit_code == 2);
  CHECK(bad_model.err.find("did you mean 'sph'") != std::string::npos);
}

TEST_CASE("stiff water holds together with the pressure floor and comes apart without it", "[validation]") {
  // The small column at k_gas 96 (c = 9.8 m/s, 4.7 times the flow), dt auto: measured front errors 0.111
  // with sph.pressure_floor = 0 and 1.56 without (the free surface's tension pulling it apart). Results
  // are the same bits on every target and thread count, so the bounds only leave room for another compiler.
  const Registry reg = builtin_registry();
  auto front_error = [&](const char* floor) {
    std::vector<std::string> sets = {"sph.gas_stiffness=96", "simulation.dt=\"auto\"", "simulation.time=0.22",
                                     "simulation.steps=100000000"};
    if (floor) sets.push_back(std::string("sph.pressure_floor=") + floor);
    const Scene scene = load_scene(test::source_path("scenes/validation/dam_break_small.toml"), sets, reg);
    const CaseResult r = find_case("dam_break_small")->run(scene, reg);
    REQUIRE(r.failure.empty());
    return r.metrics[0];
  };
  CHECK(front_error("0") < 0.2);
  CHECK(front_error(nullptr) > 1.0);
}

TEST_CASE("a refined sweep run scales lengths with the spacing and inverse lengths against it",
          "[validation]") {
  // sph with its viscosity declared as if it were 1 / length (a Morse potential's a), at half the spacing:
  // the kernel length halves, that parameter doubles, the particle mass falls by 8.
  const Registry builtin = builtin_registry();
  Registry reg;
  ModelEntry sph = *builtin.find_model("sph");
  sph.testing.inverse_lengths = {"viscosity"};
  reg.add(sph);
  reg.add(*builtin.find_model("spring_mass"));  // the scene has its table too
  for (const auto& i : builtin.integrators()) reg.add(i);
  const std::string scenes = test::source_path("scenes/validation");
  SweepRun run{"dam_break", "sph", "leapfrog", 1.0, 1.0, {}, false, {}};
  const Scene base = sweep_scene(run, scenes, reg).scene;
  run.spacing_factor = 0.5;
  const Scene fine = sweep_scene(run, scenes, reg).scene;
  CHECK(fine.blocks[0].spacing == Approx(0.5 * base.blocks[0].spacing));
  CHECK(param(fine.model_parameters, "kernel_length") ==
        Approx(0.5 * param(base.model_parameters, "kernel_length")));
  CHECK(param(fine.model_parameters, "viscosity") == Approx(2.0 * param(base.model_parameters, "viscosity")));
  CHECK(param(fine.model_parameters, "particle_mass") ==
        Approx(param(base.model_parameters, "particle_mass") / 8.0));
}
