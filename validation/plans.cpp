#include "validation/plans.h"

namespace forcelab {

std::vector<SweepRun> sweep_runs(const std::string& case_name, const std::string& model,
                                 const std::vector<std::string>& integrators,
                                 const std::vector<double>& dt_factors,
                                 const std::vector<double>& spacing_factors,
                                 const std::vector<std::pair<std::string, std::vector<double>>>& parameters,
                                 bool auto_dt, const std::vector<std::string>& scene) {
  // The parameters' combinations, the first parameter outermost.
  std::vector<std::vector<std::pair<std::string, double>>> sets = {{}};
  for (const auto& [name, values] : parameters) {
    std::vector<std::vector<std::pair<std::string, double>>> next;
    for (const auto& set : sets)
      for (double v : values) {
        next.push_back(set);
        next.back().emplace_back(name, v);
      }
    sets = std::move(next);
  }
  std::vector<SweepRun> runs;
  for (const auto& integrator : integrators)
    for (double spacing : spacing_factors)
      for (const auto& set : sets)
        for (double dt : dt_factors)
          runs.push_back({case_name, model, integrator, dt, spacing, set, auto_dt, scene});
  return runs;
}

namespace {

// spring_mass's runs of the validation cases.
std::vector<SweepRun> spring_mass_plan(bool full) {
  const std::vector<std::string> all = {"explicit_euler", "symplectic_euler", "leapfrog", "rk4"};
  const auto fluid = full ? std::vector<std::string>{"symplectic_euler", "leapfrog", "rk4"}
                          : std::vector<std::string>{"leapfrog"};
  const auto spacings = full ? std::vector<double>{1.0, 0.5, 0.35} : std::vector<double>{1.0, 0.5};
  // The pair cases cost milliseconds: every integrator over two decades of dt.
  auto runs =
      sweep_runs("spring_pair", "spring_mass", all, {100, 30, 10, 3, 1}, {1.0}, {{"damping", {0.0, 0.02}}});
  for (auto& r : sweep_runs("oscillator", "spring_mass", all, {8, 4, 2, 1, 0.5, 0.25}, {1.0}, {}))
    runs.push_back(std::move(r));
  // The default sweep runs the finer spacing at the scene's dt, and at dt = "auto" with the softer springs
  // only (there the stiffest took 73 s on one core, of the 990 s all runs took), so that `make compare`
  // takes ten minutes.
  for (auto& r : sweep_runs("dam_break", "spring_mass", fluid, {1, 0.5, 0.25},
                            full ? spacings : std::vector{1.0}, {{"stiffness", {50.0, 200.0, 800.0}}}))
    runs.push_back(std::move(r));
  if (!full)
    for (auto& r :
         sweep_runs("dam_break", "spring_mass", fluid, {1}, {0.5}, {{"stiffness", {50.0, 200.0, 800.0}}}))
      runs.push_back(std::move(r));
  // dt = "auto" at each stiffness, to four times the stiffest fixed-dt one.
  for (auto& r : sweep_runs("dam_break", "spring_mass", {"leapfrog"}, {1}, {1.0},
                            {{"stiffness", {50.0, 200.0, 800.0, 3200.0}}}, true))
    runs.push_back(std::move(r));
  for (auto& r : sweep_runs(
           "dam_break", "spring_mass", {"leapfrog"}, {1}, full ? std::vector{0.5, 0.35} : std::vector{0.5},
           {{"stiffness", full ? std::vector{50.0, 200.0, 800.0, 3200.0} : std::vector{50.0, 200.0}}}, true))
    runs.push_back(std::move(r));
  // The other dam breaks, at their own setting and at dt = "auto" over the stiffnesses.
  // The small column's particles weigh an eighth: its stiffnesses are an eighth too, the same k / M.
  for (const auto& [c, scale] : {std::pair{"dam_break_small", 0.125}, std::pair{"dam_break_ko", 1.0}}) {
    for (auto& r : sweep_runs(c, "spring_mass", {"leapfrog"}, {1}, {1.0}, {})) runs.push_back(std::move(r));
    for (auto& r :
         sweep_runs(c, "spring_mass", {"leapfrog"}, {1}, {1.0},
                    {{"stiffness", {50.0 * scale, 200.0 * scale, 800.0 * scale, 3200.0 * scale}}}, true))
      runs.push_back(std::move(r));
  }
  return runs;
}

// sph's runs of the validation cases.
std::vector<SweepRun> sph_plan(bool full) {
  const auto fluid = full ? std::vector<std::string>{"symplectic_euler", "leapfrog", "rk4"}
                          : std::vector<std::string>{"leapfrog"};
  const auto spacings = full ? std::vector<double>{1.0, 0.5, 0.35} : std::vector<double>{1.0, 0.5};
  std::vector<SweepRun> runs;
  auto add = [&](std::vector<SweepRun> more) {
    for (auto& r : more) runs.push_back(std::move(r));
  };
  // Fixed dt, for the integrators' comparison, at the stiffnesses stable at the scene's dt. The default
  // sweep leaves out what costs most and adds least (half the step on the hydrostatic column, the finer
  // spacing but at the scene's dt, the stiffer water at the finer spacing), so that `make compare` takes
  // ten minutes on two cores; `full` runs every combination.
  add(sweep_runs("hydrostatic", "sph", fluid, full ? std::vector<double>{1, 0.5} : std::vector<double>{1},
                 full ? std::vector<double>{1.0, 0.7} : std::vector<double>{1.0},
                 {{"gas_stiffness", {1.5, 6.0, 24.0}}}));
  add(sweep_runs("dam_break", "sph", fluid, {1, 0.5, 0.25}, full ? spacings : std::vector<double>{1.0},
                 {{"gas_stiffness", {1.5, 6.0, 24.0}}}));
  if (!full) add(sweep_runs("dam_break", "sph", fluid, {1}, {0.5}, {{"gas_stiffness", {1.5, 6.0, 24.0}}}));
  add(sweep_runs("dam_break", "sph", {"leapfrog"}, {1}, {1.0},
                 {{"gas_stiffness", {1.5}}, {"viscosity", {0.02, 0.5}}}));
  add(sweep_runs("resting_block", "sph", fluid, {1, 0.5}, {1.0}, {{"gas_stiffness", {1.5, 6.0, 24.0}}}));
  // dt = "auto" at each stiffness, up to a sound speed c = sqrt(k_gas) of 21 m/s: 10 times the dam
  // break's fastest flow, about 2 sqrt(g 2a) = 2.1 m/s, so that its density varies by about 1% (Monaghan
  // 1994). With sph.pressure_floor = 0: without it, from k_gas 96 on the free surface's tension pulls the
  // column apart (dam-break front error 1.65 at 96 against 0.030 with the floor; docs/validation.md), so
  // the runs without it are at the scene's spacing only, to show that.
  const std::vector<double> stiffnesses = {1.5, 6.0, 24.0, 96.0, 450.0};
  const std::vector<std::string> floor = {"sph.pressure_floor=0"};
  add(sweep_runs("dam_break", "sph", {"leapfrog"}, {1}, {1.0}, {{"gas_stiffness", stiffnesses}}, true));
  add(sweep_runs("dam_break", "sph", {"leapfrog"}, {1}, full ? spacings : std::vector<double>{1.0},
                 {{"gas_stiffness", stiffnesses}}, true, floor));
  if (!full)  // the finer spacing at the stiffness the setting is chosen at (measured: docs/validation.md)
    add(sweep_runs("dam_break", "sph", {"leapfrog"}, {1}, {0.5}, {{"gas_stiffness", {96.0}}}, true, floor));
  add(sweep_runs("hydrostatic", "sph", {"leapfrog"}, {1}, {1.0},
                 {{"gas_stiffness",
                   full ? std::vector<double>{1.5, 6.0, 24.0, 96.0} : std::vector<double>{1.5, 6.0, 96.0}}},
                 true, floor));
  add(sweep_runs("resting_block", "sph", {"leapfrog"}, {1}, {1.0}, {{"gas_stiffness", stiffnesses}}, true,
                 floor));
  // The walls as boundary particles (walls.particles), at dt = "auto", at the stiffnesses where they hold:
  // from k_gas 24 on the column heats up under them (hydrostatic pressure error 0.52 at 24 and 5.8 at 96,
  // measured, the step shrinking to a fifth; docs/validation.md).
  const std::vector<std::string> walls = {"walls.particles=true", "sph.pressure_floor=0"};
  add(sweep_runs("hydrostatic", "sph", {"leapfrog"}, {1}, {1.0}, {{"gas_stiffness", {1.5, 6.0}}}, true,
                 walls));
  add(sweep_runs("dam_break", "sph", {"leapfrog"}, {1}, full ? spacings : std::vector<double>{1.0},
                 {{"gas_stiffness", {1.5, 6.0}}}, true, walls));
  // The other dam breaks, at their own setting (the seed's) and at dt = "auto" over the stiffnesses.
  for (const char* c : {"dam_break_small", "dam_break_ko"}) {
    add(sweep_runs(c, "sph", {"leapfrog"}, {1}, {1.0}, {}));
    add(sweep_runs(c, "sph", {"leapfrog"}, {1}, {1.0}, {{"gas_stiffness", stiffnesses}}, true, floor));
    add(sweep_runs(c, "sph", {"leapfrog"}, {1}, {1.0}, {{"gas_stiffness", {1.5, 6.0}}}, true, walls));
  }
  // The tanks of boundary particles (Lobovsky's, SPHERIC Test 2's), at their scenes' setting: the full
  // sweep only, since SPHERIC Test 2's 6 s take 22 minutes on 2 threads (docs/validation.md).
  if (full)
    for (const char* c : {"lobovsky_2014", "spheric_test2"})
      add(sweep_runs(c, "sph", {"leapfrog"}, {1}, {1.0}, {}));
  return runs;
}

// wcsph's runs: every case with its scene for wcsph (CASE.wcsph.toml: tanks of boundary particles), at
// the scenes' setting. The default holds every case but SPHERIC Test 2's large tank (on one core with
// Adami's walls: the hydrostatic column 46 s, the dam breaks 52, 42 and 213 s, Lobovsky's tank 135 s), so
// that `make compare` takes its ten minutes; the tank is in the full sweep.
std::vector<SweepRun> wcsph_plan(bool full) {
  std::vector<SweepRun> runs;
  for (const char* c : {"hydrostatic", "dam_break", "dam_break_small", "dam_break_ko", "lobovsky_2014"})
    for (auto& r : sweep_runs(c, "wcsph", {"leapfrog"}, {1}, {1.0}, {}, true)) runs.push_back(std::move(r));
  if (full)
    for (auto& r : sweep_runs("spheric_test2", "wcsph", {"leapfrog"}, {1}, {1.0}, {}, true))
      runs.push_back(std::move(r));
  return runs;
}

}  // namespace

std::vector<SweepRun> study_plan(bool full) {
  std::vector<SweepRun> runs = spring_mass_plan(full);
  for (auto& r : sph_plan(full)) runs.push_back(std::move(r));
  for (auto& r : wcsph_plan(full)) runs.push_back(std::move(r));
  return runs;
}

}  // namespace forcelab
