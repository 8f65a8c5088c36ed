#pragma once
// Validation cases: a scene in scenes/validation/, the error metrics it is judged by and the reference each
// is measured against (an analytic solution or published data; see the README's "Validation"). The study's
// plan (validation/plans.cpp) names the cases each model runs, with its settings. A case runs its scene, with
// any overrides, to the end and returns its metrics and what the run cost; the sweep (validation/sweep.h)
// runs every case over dt, resolution, stiffness, viscosity, integrator and model.
#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/registry.h"
#include "core/scene.h"

namespace forcelab {

struct CaseResult {
  std::size_t particles = 0;
  long steps = 0;
  double wall_seconds = 0.0;  // the steps and the measurements taken during them; not the setup
  double simulated_seconds = 0.0;
  std::string failure;  // why the run guard stopped the run (the metrics are then NaN); empty if it did not
  std::vector<double> metrics;  // in the order of ValidationCase::metrics
  // What a case compares with its reference point by point, where it has such a curve (dam_break: the
  // front Z at each Martin & Moyce T the run reaches), as (x, y) pairs.
  std::vector<std::array<double, 2>> curve;
};

struct ValidationCase {
  std::string name;  // also the scene's file name: scenes/validation/<name>.toml
  std::string description;
  std::vector<std::string> metrics;  // relative errors (dimensionless); the first is the headline
  std::function<CaseResult(const Scene&, const Registry&)> run;
  // The errors a setting is judged by in the report, per metric (none: the case has no target).
  std::vector<std::pair<std::string, double>> targets = {};
  // Whether the report's recommended setting is chosen on this case: its run at dt "auto" and the scene's
  // spacing with the lowest headline error; every case is then run at that setting.
  bool chooses_setting = false;
  // The published points the case's curve (CaseResult::curve) is compared with: a CSV beside the scene
  // (read_reference's format); empty where the case has no curve.
  std::string curve_reference = {};
};

const std::vector<ValidationCase>& validation_cases();

// The scene file of a case (or of a stability scene) named `name` in `dir` for a model: the model's own,
// NAME.MODEL.toml, where it has one (wcsph's tanks of boundary particles), else NAME.toml.
std::string scene_path(const std::string& dir, const std::string& name, const std::string& model);

// nullptr when there is none of that name.
const ValidationCase* find_case(const std::string& name);

// A published series' points (T, Z), read from a CSV beside the dam-break scene: '#' comments, then the
// header (T,Z for a surge front, tau,eta for a column's height), then rows of two positive numbers, the
// first increasing.
struct FrontPoint {
  double T, Z;
};
std::vector<FrontPoint> read_reference(const std::string& path, const std::string& header_line);
std::vector<FrontPoint> read_front_reference(const std::string& path);  // header T,Z

}  // namespace forcelab
