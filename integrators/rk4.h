#pragma once
// rk4: the classic fourth-order Runge-Kutta method on y = (x, v, q), y' = (v, a, q'), q the integrated
// state (ParticleSet::integrated()):
//   k1 = f(y0), k2 = f(y0 + dt/2 k1), k3 = f(y0 + dt/2 k2), k4 = f(y0 + dt k3),
//   y1 = y0 + dt/6 (k1 + 2 k2 + 2 k3 + k4).
// Three evaluations per step besides the one at y0. y0 and the running sums live in registered columns,
// so they follow the particles when an evaluation reorders them.
#include <array>
#include <vector>

#include "core/integrator.h"

namespace forcelab {

class Rk4 final : public Integrator {
 public:
  static constexpr std::string_view kName = "rk4";
  std::string_view name() const override { return kName; }
  void attach(ParticleSet& p) override;
  void advance(ParticleSet& p, float dt, const Evaluate& evaluate) override;

 private:
  // The columns of one component of y: y0 and the running sum of the stages' rates.
  struct Saved {
    std::size_t y0, sum;
  };
  // A component of y with its rate and saved columns. Valid until the next evaluation.
  struct Component {
    float *y, *rate;
    float *y0 = nullptr, *sum = nullptr;
  };
  std::vector<Component> components(ParticleSet& p) const;
  // Adds w * y' to the sums, then moves to y0 + c * y'.
  void stage(ParticleSet& p, float w, float c, bool first) const;
  std::vector<Saved> saved_;  // x, v (by axis), then each integrated column's
};

}  // namespace forcelab
