#include "core/model_testing.h"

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

}  // namespace forcelab
