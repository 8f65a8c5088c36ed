#pragma once
// The validation study's plan: which runs of which validation case the work-precision sweep makes, for each
// model that has runs there (validation/plans.cpp). A model registered without runs is still checked,
// benchmarked and mapped for stability; it simply has no rows in the sweep.
#include <string>
#include <utility>
#include <vector>

namespace forcelab {

// One run of the work-precision sweep: a validation case's scene (scenes/validation/<case_name>.toml) run
// by `model` with `integrator`, its particle spacing times spacing_factor, these of the model's
// parameters set, and its dt times dt_factor times spacing_factor; or with auto_dt, dt = "auto" at
// dt_safety 0.5 times dt_factor for the scene's simulated time (its steps times its dt).
struct SweepRun {
  std::string case_name, model, integrator;
  double dt_factor = 1.0, spacing_factor = 1.0;
  std::vector<std::pair<std::string, double>> parameters;
  bool auto_dt = false;
  std::vector<std::string> scene;  // scene overrides (KEY=VALUE, as forcelab run --set), e.g. walls.particles
};

// Every combination of integrator x spacing factor x each parameter's values x dt factor, in that nesting.
std::vector<SweepRun> sweep_runs(const std::string& case_name, const std::string& model,
                                 const std::vector<std::string>& integrators,
                                 const std::vector<double>& dt_factors,
                                 const std::vector<double>& spacing_factors,
                                 const std::vector<std::pair<std::string, std::vector<double>>>& parameters,
                                 bool auto_dt = false, const std::vector<std::string>& scene = {});

// The study's runs (`full`: the larger sweep, FULL=1), every model's, in the order the sweep makes them.
std::vector<SweepRun> study_plan(bool full);

}  // namespace forcelab
