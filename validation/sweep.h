#pragma once
// The work-precision sweep: every validation case over dt, resolution, stiffness, viscosity, integrator and
// model, one CSV row per run (what it cost and each error metric), for reports/work_precision.py.
//
// A run's settings are relative to its scene, so one table of factors serves every case:
//   spacing  the particle spacing times spacing_factor; the particle mass scales with its cube, sph's kernel
//            length and spring_mass's particle radius with it, so density and neighbour counts stay those
//            of the scene;
//   dt       the scene's dt times dt_factor times spacing_factor (the stable step shrinks with the spacing),
//            with the number of steps chosen to keep the scene's simulated time;
//   parameters  any of the model's parameters, set.
// The model says which of its parameters are lengths (ModelTesting::lengths), which scale as 1 / length
// (ModelTesting::inverse_lengths) and which is its stiffness.
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/csv_io.h"
#include "core/registry.h"
#include "engine/simulation.h"
#include "validation/plans.h"
#include "validation/validation.h"

namespace forcelab {

// The sweep: the study's runs (validation/plans.h) of the registered models, default or `full`.
std::vector<SweepRun> default_sweep(const Registry& registry, bool full);
// The validation cases the study runs a model on, in the plan's order.
std::vector<std::string> cases_of(const std::string& model);

// Which runs of the sweep: those of these cases and models (all where empty), of the default or the full
// sweep, or (own) each case and model's scene once as it is, with the overrides, at its own integrator.
// Throws InputError naming an unknown case or model.
struct SweepSelection {
  std::vector<std::string> cases, models, sets;
  std::string scenes = "scenes/validation";
  bool full = false, own = false;
};
std::vector<SweepRun> select_sweep(const Registry& registry, const SweepSelection& s);

// The registered models that have no validation case.
std::vector<std::string> models_without_cases(const Registry& registry);

// The scene of a run: the case's scene under scenes_dir with the run's settings as overrides.
struct SweepScene {
  Scene scene;
  bool own_setting;       // the scene file's setting unchanged but for the model: the seed's, where it uses
                          // Table 6.2
  std::string stiffness;  // the model's stiffness parameter (ModelTesting::stiffness), for the CSV
  std::string setting;    // setting_of(the run)
};

// What a run changes of its case's scene but for the spacing, as one line: its integrator, "dt auto F" or
// "dt xF", each parameter it sets and each scene override, e.g. "leapfrog, dt auto 0.5, gas_stiffness 96,
// sph.pressure_floor=0". Runs of the same line on different cases are at the same setting.
std::string setting_of(const SweepRun& run);
// `extra` overrides (KEY=VALUE, as for forcelab run --set) are applied first, for every run.
SweepScene sweep_scene(const SweepRun& run, const std::string& scenes_dir, const Registry& registry,
                       const std::vector<std::string>& extra = {});

// The sweep loop of the CLI and the Python module: each run's scene (sweep_scene, with the selection's
// overrides) run by its case, in order, each result handed to done(k, scene, result) as it finishes.
void run_sweep(const std::vector<SweepRun>& runs, const SweepSelection& s, const Registry& registry,
               const std::function<void(std::size_t k, const SweepScene&, const CaseResult&)>& done);

// A run's lines: its row of the main CSV (no newline), its curve's rows (each ending in a newline), and a
// one-line summary for a progress line: case, model, integrator, dt, particles and wall time.
struct SweepRows {
  std::string line, curves, summary;
};
// The lines SweepWriter writes for a run, `row` its row in the main CSV (1 for the first after the header).
SweepRows sweep_rows(const SweepScene& run, const std::string& case_name, const CaseResult& result, long row);

// run_sweep spread over the ranks of an mpirun (core/ranks.h: farm_tasks), each run on whichever rank is
// free; on rank 0, done(k, rows) for every run in the runs' order, as soon as it and all before it are in.
// On one rank, run_sweep's loop. The rows are those of run_sweep on one process but for wall_s.
void farm_sweep(const std::vector<SweepRun>& runs, const SweepSelection& s, const Registry& registry,
                const std::function<void(std::size_t k, const SweepRows&)>& done);

// One run's row: the columns SweepWriter writes, in its order, with the case's own metrics only (empty
// where a metric could not be measured).
std::vector<std::pair<std::string, std::string>> sweep_row(const SweepScene& run,
                                                           const std::string& case_name,
                                                           const CaseResult& result);

// Writes the CSV header, then one row per run as it finishes:
//   case,model,integrator,dt,steps,spacing,stiffness,viscosity,damping,particles,wall_s,status,seed,dt_auto,
//   boundary,pressure_floor,setting,<metrics>
// status is ok, unstable (the run guard stopped the run: Simulation::step) or unmeasured (the run ended
// before the case could measure, e.g. a contact that had not finished); seed is 1 for the scene's own
// setting (SweepScene::own_setting); dt_auto is the fraction of the stable step a run at dt = "auto" took
// (its dt is then the mean step), empty for a fixed dt; boundary is the walls' kind, penalty or particles
// (walls.particles). <metrics> is the union of every case's metric names,
// empty where a case has none or could not measure. With a curves path, each run's CaseResult::curve goes
// there too, one row per point:
//   run,case,model,x,y        (run: the run's row in the main CSV, 1 for the first row after the header)
class SweepWriter {
 public:
  explicit SweepWriter(const std::string& path, const std::string& curves_path = "");
  void write(const SweepScene& run, const std::string& case_name, const CaseResult& result);
  void append(const SweepRows& rows);  // a run's lines (sweep_rows), as write does

 private:
  std::string path_;
  OutputFile file_, curves_;
  long rows_ = 0;
};

}  // namespace forcelab
