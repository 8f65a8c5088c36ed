#pragma once
// The conformance suite (`forcelab check MODEL`): what every model must keep, checked on any registered
// model, built in or loaded from a plug-in. Each check runs on the model's test state: the blocks of its
// test scene (ModelTesting::scene) with every position jittered by up to 5% of the block's spacing and
// random velocities of 2% of a spacing per stable step, with no gravity and no walls, so that only the
// model acts. The checks:
//   forces sum to zero       the internal forces' total, against the float rounding of the sums
//   conserved totals         the rates of each integrated column the model conserves (ForceModel::
//                            conserved) sum to zero, against the same rounding
//   permutation              results follow the particles when they are shuffled in memory
//   threads                  bitwise the same results on 1, 2 and 3 threads, with every integrator
//   simd targets             bitwise the same results on every SIMD target this CPU runs
//                            (both: the core columns and the integrated state with its rates)
//   reused grid              a grid reused under a Verlet skin gives the accelerations of a fresh one
//   finish once              Finish is called once per particle, with its final acceleration, and no
//                            velocity is read after it
//   guard scan               the run guard's extremes are those of the state the step left
//   reference                the accelerations against the model's double-precision evaluation of the
//                            same pair terms over every pair (ForceModel::reference_accelerations)
//   energy gradient          force = minus the gradient of the potential energy, by central differences,
//                            where the model has one (at rest, so that only conservative forces act)
//   stable_dt honest         leapfrog at a fixed 0.9 times the model's stable step for the test state's
//                            first state stays bounded for 200 such steps (against a run at an eighth of it)
// A check a model cannot take (no reference, no potential energy) is reported as skipped, not passed.
#include <functional>
#include <string>
#include <vector>

#include "core/registry.h"

namespace forcelab {

struct CheckResult {
  std::string name;
  enum class Status { passed, failed, skipped } status;
  std::string detail;  // what was measured
};

// Runs every check on the model, calling report after each.
std::vector<CheckResult> run_conformance(const std::string& model, const Registry& registry,
                                         const std::function<void(const CheckResult&)>& report = {});

// The suite with one line per check on stdout and a last line with the count; true if none failed.
bool check_model_conforms(const std::string& model, const Registry& registry);

}  // namespace forcelab
