#include "validation/sweep.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>
#include <fmt/format.h>

#include "core/csv_io.h"
#include "core/error.h"
#include "core/overrides.h"
#include "core/ranks.h"

namespace forcelab {

std::vector<SweepRun> default_sweep(const Registry& registry, bool full) {
  std::vector<SweepRun> runs;
  for (auto& r : study_plan(full))
    if (registry.find_model(r.model)) runs.push_back(std::move(r));
  return runs;
}

std::vector<std::string> cases_of(const std::string& model) {
  std::vector<std::string> cases;
  for (const auto& r : study_plan(false))
    if (r.model == model && std::find(cases.begin(), cases.end(), r.case_name) == cases.end())
      cases.push_back(r.case_name);
  return cases;
}

std::vector<std::string> models_without_cases(const Registry& registry) {
  std::vector<std::string> names;
  for (const auto& m : registry.models())
    if (cases_of(m.name).empty()) names.push_back(m.name);
  return names;
}

std::string setting_of(const SweepRun& run) {
  std::vector<std::string> parts = {run.integrator};
  if (run.auto_dt)
    parts.push_back(fmt::format("dt auto {:g}", std::min(1.0, 0.5 * run.dt_factor)));
  else if (run.dt_factor != 1.0)
    parts.push_back(fmt::format("dt x{:g}", run.dt_factor));
  for (const auto& [name, value] : run.parameters) parts.push_back(fmt::format("{} {:g}", name, value));
  for (const auto& o : run.scene) parts.push_back(o);
  return fmt::format("{}", fmt::join(parts, ", "));
}

SweepScene sweep_scene(const SweepRun& run, const std::string& scenes_dir, const Registry& registry,
                       const std::vector<std::string>& extra) {
  if (!find_case(run.case_name)) throw InputError(fmt::format("no validation case '{}'", run.case_name));
  const ModelEntry* model = registry.find_model(run.model);
  if (!model) throw InputError(fmt::format("sweep: no model '{}'", run.model));
  const std::string path = scene_path(scenes_dir, run.case_name, run.model);
  Overrides overrides(extra);
  overrides.set("simulation.model", run.model).set("simulation.integrator", run.integrator);
  const Scene base = load_scene(path, overrides.lines(), registry);
  // 9 significant digits: those of the committed sweeps (a float's round trip, not a double's).
  auto set = [&](const std::string& key, double value) { overrides.set(key, value, 9); };
  const double f = run.spacing_factor;
  if (f != 1.0) {
    // Each [[block]]'s and [[box]]'s spacing once (a box is several blocks of one origin).
    for (std::size_t b = 0; b < base.blocks.size(); ++b)
      if (b == 0 || base.block_origin[b] != base.block_origin[b - 1])
        set(base.block_origin[b] + ".spacing", base.blocks[b].spacing * f);
    set(run.model + ".particle_mass", param(base.model_parameters, "particle_mass") * f * f * f);
    if (base.boundary_mass) set("kinds.boundary_mass", *base.boundary_mass * f * f * f);
    for (const auto& length : model->testing.lengths)
      set(run.model + "." + length, param(base.model_parameters, length) * f);
    for (const auto& inverse : model->testing.inverse_lengths)
      set(run.model + "." + inverse, param(base.model_parameters, inverse) / f);
  }
  if (run.auto_dt) {  // the scene's simulated time at a fraction of the model's stable step
    overrides.set("simulation.dt", "auto");
    set("simulation.dt_safety", std::min(1.0, 0.5 * run.dt_factor));
    set("simulation.time", base.end_time.value_or(double(base.steps) * base.dt));
    overrides.set("simulation.steps", std::numeric_limits<long>::max());
  } else if (const double dt = base.dt * run.dt_factor * f; dt != base.dt) {
    set("simulation.dt", dt);
    overrides.set("simulation.steps", std::lround(double(base.steps) * base.dt / dt));
  }
  for (const auto& [name, value] : run.parameters) set(run.model + "." + name, value);
  overrides.add(run.scene);
  Scene scene = load_scene(path, overrides.lines(), registry);
  // The scene's own setting: its dt, or for a scene at dt = "auto" a run at its dt_safety.
  const bool own_dt = !run.auto_dt || (base.auto_dt && scene.dt_safety == base.dt_safety);
  bool own = base.integrator == load_scene(path, extra, registry).integrator && own_dt && run.scene.empty() &&
             scene.dt == base.dt && scene.model_parameters == base.model_parameters;
  for (std::size_t b = 0; b < base.blocks.size(); ++b)
    own = own && scene.blocks[b].spacing == base.blocks[b].spacing;
  return {std::move(scene), own, model->testing.stiffness, setting_of(run)};
}

namespace {
constexpr std::size_t kFixedColumns = 17;  // sweep_row's columns before the metrics
}  // namespace

namespace {
// The metric columns: the union of every case's metric names, in the cases' order.
const std::vector<std::string>& metric_columns() {
  static const std::vector<std::string> metrics = [] {
    std::vector<std::string> m;
    for (const auto& c : validation_cases())
      for (const auto& name : c.metrics)
        if (std::find(m.begin(), m.end(), name) == m.end()) m.push_back(name);
    return m;
  }();
  return metrics;
}
}  // namespace

SweepWriter::SweepWriter(const std::string& path, const std::string& curves_path)
    : path_(path),
      file_(open_output(path)),
      curves_(curves_path.empty() ? OutputFile(nullptr, &std::fclose) : open_output(curves_path)) {
  if (curves_) fmt::print(curves_.get(), "run,case,model,x,y\n");
  fmt::print(file_.get(),
             "case,model,integrator,dt,steps,spacing,stiffness,viscosity,damping,particles,wall_s,"
             "status,seed,dt_auto,boundary,pressure_floor,setting");
  for (const auto& m : metric_columns()) fmt::print(file_.get(), ",{}", m);
  fmt::print(file_.get(), "\n");
}

std::vector<std::pair<std::string, std::string>> sweep_row(const SweepScene& run,
                                                           const std::string& case_name,
                                                           const CaseResult& result) {
  const ValidationCase& c = *find_case(case_name);
  const Scene& scene = run.scene;
  auto value = [&](const char* name) {
    return scene.model_parameters.count(name) ? fmt::format("{:.9g}", param(scene.model_parameters, name))
                                              : std::string();
  };
  bool measured = true;
  for (double m : result.metrics) measured = measured && std::isfinite(m);
  // With dt = "auto", the mean step taken, and dt_auto the fraction of the stable step.
  const double dt =
      scene.auto_dt && result.steps > 0 ? result.simulated_seconds / double(result.steps) : scene.dt;
  const std::string floor = value("pressure_floor");
  std::vector<std::pair<std::string, std::string>> row = {
      {"case", c.name},
      {"model", scene.model},
      {"integrator", scene.integrator},
      {"dt", fmt::format("{:.9g}", dt)},
      {"steps", fmt::format("{}", result.steps)},
      {"spacing", fmt::format("{:.9g}", scene.blocks.empty() ? 0.0 : scene.blocks[0].spacing)},
      {"stiffness", run.stiffness.empty() ? std::string() : value(run.stiffness.c_str())},
      {"viscosity", value("viscosity")},
      {"damping", value("damping")},
      {"particles", fmt::format("{}", result.particles)},
      {"wall_s", fmt::format("{:.6g}", result.wall_seconds)},
      {"status", !result.failure.empty() ? "unstable"
                 : measured              ? "ok"
                                         : "unmeasured"},
      {"seed", run.own_setting ? "1" : "0"},
      {"dt_auto", scene.auto_dt ? fmt::format("{:g}", scene.dt_safety) : std::string()},
      // The walls: boundary particles of [[box]] or [[block]] kind, walls.particles' closed form, or the
      // penalty walls.
      {"boundary", std::any_of(scene.blocks.begin(), scene.blocks.end(),
                               [](const Block& b) { return b.kind != Kind::kFluid; })
                       ? "boundary particles"
                   : scene.wall_particles ? "particles"
                                          : "penalty"},
      {"pressure_floor", floor == "-inf" ? std::string() : floor},
      {"setting", run.setting}};
  for (std::size_t k = 0; k < c.metrics.size(); ++k)
    row.emplace_back(c.metrics[k], std::isfinite(result.metrics[k]) ? fmt::format("{:.6g}", result.metrics[k])
                                                                    : std::string());
  return row;
}

namespace {
// A CSV field (RFC 4180): quoted, its quotes doubled, where it holds a comma or a quote.
std::string csv_field(const std::string& value) {
  if (value.find_first_of(",\"") == std::string::npos) return value;
  std::string out = "\"";
  for (char c : value) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}
}  // namespace

SweepRows sweep_rows(const SweepScene& run, const std::string& case_name, const CaseResult& result,
                     long row) {
  const auto cells = sweep_row(run, case_name, result);
  SweepRows rows;
  for (std::size_t k = 0; k < kFixedColumns; ++k) {
    if (k) rows.line += ',';
    rows.line += csv_field(cells[k].second);
  }
  for (const auto& m : metric_columns()) {
    const auto at =
        std::find_if(cells.begin() + kFixedColumns, cells.end(), [&](const auto& c) { return c.first == m; });
    rows.line += "," + (at == cells.end() ? std::string() : at->second);
  }
  for (const auto& [x, y] : result.curve)
    rows.curves += fmt::format("{},{},{},{:.6g},{:.6g}\n", row, case_name, run.scene.model, x, y);
  rows.summary = fmt::format("{} {} {} dt {:.3g} s, {} particles: {:.2f} s{}", case_name, run.scene.model,
                             run.scene.integrator, run.scene.dt, result.particles, result.wall_seconds,
                             result.failure.empty() ? "" : " (stopped: " + result.failure + ")");
  return rows;
}

void SweepWriter::write(const SweepScene& run, const std::string& case_name, const CaseResult& result) {
  append(sweep_rows(run, case_name, result, rows_ + 1));
}

void SweepWriter::append(const SweepRows& rows) {
  fmt::print(file_.get(), "{}\n", rows.line);
  std::fflush(file_.get());
  ++rows_;
  if (curves_) {
    fmt::print(curves_.get(), "{}", rows.curves);
    std::fflush(curves_.get());
  }
}

void run_sweep(const std::vector<SweepRun>& runs, const SweepSelection& s, const Registry& registry,
               const std::function<void(std::size_t k, const SweepScene&, const CaseResult&)>& done) {
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const SweepScene scene = sweep_scene(runs[k], s.scenes, registry, s.sets);
    done(k, scene, find_case(runs[k].case_name)->run(scene.scene, registry));
  }
}

void farm_sweep(const std::vector<SweepRun>& runs, const SweepSelection& s, const Registry& registry,
                const std::function<void(std::size_t k, const SweepRows&)>& done) {
  farm_tasks(
      runs.size(),
      [&](std::size_t k) {
        const SweepScene scene = sweep_scene(runs[k], s.scenes, registry, s.sets);
        const SweepRows rows = sweep_rows(
            scene, runs[k].case_name, find_case(runs[k].case_name)->run(scene.scene, registry), long(k) + 1);
        return pack_strings({rows.line, rows.curves, rows.summary});
      },
      [&](std::size_t k, const std::string& result) {
        const auto parts = unpack_strings(result);
        done(k, SweepRows{parts.at(0), parts.at(1), parts.at(2)});
      });
}

std::vector<SweepRun> select_sweep(const Registry& registry, const SweepSelection& o) {
  for (const auto& name : o.cases)
    if (!find_case(name)) {
      std::vector<std::string> names;
      for (const auto& c : validation_cases()) names.push_back(c.name);
      throw InputError(fmt::format("--case {}: no such validation case (did you mean '{}'?)", name,
                                   nearest_name(name, names)));
    }
  for (const auto& name : o.models)
    if (!registry.find_model(name)) {
      std::vector<std::string> names;
      for (const auto& m : registry.models()) names.push_back(m.name);
      throw InputError(
          fmt::format("--model {}: no such model (did you mean '{}'?)", name, nearest_name(name, names)));
    }
  std::vector<SweepRun> runs;
  for (const auto& r : default_sweep(registry, o.full))
    if ((o.cases.empty() || std::find(o.cases.begin(), o.cases.end(), r.case_name) != o.cases.end()) &&
        (o.models.empty() || std::find(o.models.begin(), o.models.end(), r.model) != o.models.end()))
      runs.push_back(r);
  if (!o.own) return runs;
  std::vector<SweepRun>
      own;  // each case and model once: its scene as it is (with the sets) at its integrator
  for (const auto& r : runs)
    if (std::none_of(own.begin(), own.end(),
                     [&](const SweepRun& q) { return q.case_name == r.case_name && q.model == r.model; })) {
      Overrides sets(o.sets);
      sets.set("simulation.model", r.model);
      const Scene scene = load_scene(scene_path(o.scenes, r.case_name, r.model), sets.lines(), registry);
      SweepRun q;
      q.case_name = r.case_name, q.model = r.model, q.integrator = scene.integrator;
      // A scene at dt = "auto" runs as the sweep's run at its dt_safety, and is labelled as that run is.
      if (scene.auto_dt) q.auto_dt = true, q.dt_factor = 2.0 * scene.dt_safety;
      own.push_back(std::move(q));
    }
  return own;
}

}  // namespace forcelab
