#include "validation/sweep.h"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "core/csv_io.h"
#include "core/error.h"

namespace forcelab {

namespace {

// Every combination of the given values, around the scene's own setting.
void product(std::vector<SweepRun>& out, const std::string& case_name, const std::string& model,
             const std::vector<std::string>& integrators, const std::vector<double>& dts,
             const std::vector<double>& spacings, const std::vector<std::optional<double>>& stiffnesses,
             const std::vector<std::optional<double>>& viscosities = {std::nullopt},
             const std::vector<std::optional<double>>& dampings = {std::nullopt}) {
  for (const auto& integrator : integrators)
    for (double spacing : spacings)
      for (const auto& k : stiffnesses)
        for (const auto& mu : viscosities)
          for (const auto& c : dampings)
            for (double dt : dts) out.push_back({case_name, model, integrator, dt, spacing, k, mu, c});
}

}  // namespace

std::vector<SweepRun> default_sweep(bool full) {
  const std::vector<std::string> all = {"explicit_euler", "symplectic_euler", "leapfrog", "rk4"};
  const std::vector<std::string> fluid = full
                                             ? std::vector<std::string>{"symplectic_euler", "leapfrog", "rk4"}
                                             : std::vector<std::string>{"leapfrog"};
  const std::vector<double> spacings =
      full ? std::vector<double>{1.0, 0.5, 0.35} : std::vector<double>{1.0, 0.5};
  std::vector<SweepRun> runs;
  // The pair cases cost milliseconds: every integrator over two decades of dt.
  product(runs, "spring_pair", "spring_mass", all, {100, 30, 10, 3, 1}, {1.0}, {std::nullopt}, {std::nullopt},
          {0.0, 0.02});
  product(runs, "oscillator", "spring_mass", all, {8, 4, 2, 1, 0.5, 0.25}, {1.0}, {std::nullopt});
  product(runs, "hydrostatic", "sph", fluid, {1, 0.5},
          full ? std::vector<double>{1.0, 0.7} : std::vector<double>{1.0}, {1.5, 6.0, 24.0});
  product(runs, "dam_break", "sph", fluid, {1, 0.5, 0.25}, spacings, {1.5, 6.0, 24.0, 96.0});
  product(runs, "dam_break", "sph", {"leapfrog"}, {1}, {1.0}, {1.5}, {0.02, 0.5});
  product(runs, "dam_break", "spring_mass", fluid, {1, 0.5, 0.25}, spacings, {50.0, 200.0, 800.0});
  product(runs, "resting_block", "sph", fluid, {1, 0.5}, {1.0}, {1.5, 6.0, 24.0});
  return runs;
}

SweepScene sweep_scene(const SweepRun& run, const std::string& scenes_dir, const Registry& registry,
                       const std::vector<std::string>& extra) {
  if (!find_case(run.case_name)) throw InputError(fmt::format("no validation case '{}'", run.case_name));
  const std::string path = scenes_dir + "/" + run.case_name + ".toml";
  std::vector<std::string> overrides = extra;
  overrides.push_back("simulation.model=\"" + run.model + "\"");
  overrides.push_back("simulation.integrator=\"" + run.integrator + "\"");
  const Scene base = load_scene(path, overrides, registry);
  auto set = [&](const std::string& key, double value) {
    overrides.push_back(fmt::format("{}={:.9g}", key, value));
  };
  const double f = run.spacing_factor;
  if (f != 1.0) {
    for (std::size_t b = 0; b < base.blocks.size(); ++b)
      set(fmt::format("block.{}.spacing", b), base.blocks[b].spacing * f);
    set(run.model + ".particle_mass", param(base.model_parameters, "particle_mass") * f * f * f);
    if (run.model == "sph") set("sph.kernel_length", param(base.model_parameters, "kernel_length") * f);
    if (run.model == "spring_mass")
      set("spring_mass.particle_radius", param(base.model_parameters, "particle_radius") * f);
  }
  const double dt = base.dt * run.dt_factor * f;
  if (dt != base.dt) {
    set("simulation.dt", dt);
    overrides.push_back(fmt::format("simulation.steps={}", std::lround(double(base.steps) * base.dt / dt)));
  }
  if (run.stiffness) set(run.model + (run.model == "sph" ? ".gas_stiffness" : ".stiffness"), *run.stiffness);
  if (run.viscosity) set(run.model + ".viscosity", *run.viscosity);
  if (run.damping) set(run.model + ".damping", *run.damping);
  Scene scene = load_scene(path, overrides, registry);
  bool own = base.integrator == load_scene(path, extra, registry).integrator && scene.dt == base.dt &&
             scene.model_parameters == base.model_parameters;
  for (std::size_t b = 0; b < base.blocks.size(); ++b)
    own = own && scene.blocks[b].spacing == base.blocks[b].spacing;
  return {std::move(scene), own};
}

SweepWriter::SweepWriter(const std::string& path, const std::string& curves_path)
    : path_(path),
      file_(open_output(path)),
      curves_(curves_path.empty() ? OutputFile(nullptr, &std::fclose) : open_output(curves_path)) {
  if (curves_) fmt::print(curves_.get(), "run,case,model,x,y\n");
  for (const auto& c : validation_cases())
    for (const auto& m : c.metrics)
      if (std::find(metrics_.begin(), metrics_.end(), m) == metrics_.end()) metrics_.push_back(m);
  fmt::print(file_.get(),
             "case,model,integrator,dt,steps,spacing,stiffness,viscosity,damping,particles,wall_s,"
             "status,seed");
  for (const auto& m : metrics_) fmt::print(file_.get(), ",{}", m);
  fmt::print(file_.get(), "\n");
}

void SweepWriter::write(const SweepScene& run, const std::string& case_name, const CaseResult& result) {
  const ValidationCase& c = *find_case(case_name);
  const Scene& scene = run.scene;
  auto value = [&](const char* name) {
    return scene.model_parameters.count(name) ? fmt::format("{:.9g}", param(scene.model_parameters, name))
                                              : std::string();
  };
  bool measured = true;
  for (double m : result.metrics) measured = measured && std::isfinite(m);
  const char* status = !result.failure.empty() ? "unstable" : measured ? "ok" : "unmeasured";
  fmt::print(file_.get(), "{},{},{},{:.9g},{},{:.9g},{},{},{},{},{:.6g},{},{}", c.name, scene.model,
             scene.integrator, scene.dt, result.steps, scene.blocks.empty() ? 0.0 : scene.blocks[0].spacing,
             value(scene.model == "sph" ? "gas_stiffness" : "stiffness"), value("viscosity"),
             value("damping"), result.particles, result.wall_seconds, status, run.own_setting ? 1 : 0);
  for (const auto& m : metrics_) {
    std::string cell;
    for (std::size_t k = 0; k < c.metrics.size(); ++k)
      if (c.metrics[k] == m && std::isfinite(result.metrics[k]))
        cell = fmt::format("{:.6g}", result.metrics[k]);
    fmt::print(file_.get(), ",{}", cell);
  }
  fmt::print(file_.get(), "\n");
  std::fflush(file_.get());
  ++rows_;
  if (curves_) {
    for (const auto& [x, y] : result.curve)
      fmt::print(curves_.get(), "{},{},{},{:.6g},{:.6g}\n", rows_, c.name, scene.model, x, y);
    std::fflush(curves_.get());
  }
}

}  // namespace forcelab
