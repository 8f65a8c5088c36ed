#pragma once
// rk4: the classic fourth-order Runge-Kutta method on y = (x, v), y' = (v, a(x, v)):
//   k1 = f(y0), k2 = f(y0 + dt/2 k1), k3 = f(y0 + dt/2 k2), k4 = f(y0 + dt k3),
//   y1 = y0 + dt/6 (k1 + 2 k2 + 2 k3 + k4).
// Three evaluations per step besides the one at y0. y0 and the running sums live in registered columns,
// so they follow the particles when an evaluation reorders them.
#include <array>

#include "core/integrator.h"

namespace forcelab {

class Rk4 final : public Integrator {
 public:
  static constexpr std::string_view kName = "rk4";
  std::string_view name() const override { return kName; }
  void attach(ParticleSet& p) override;
  void advance(ParticleSet& p, float dt, const Evaluate& evaluate) override;

 private:
  // Axis k of y0 and of the running sums of the stages' (v, a). Valid until the next evaluation.
  struct Saved {
    float *x0, *v0, *sum_x, *sum_v;
  };
  Saved saved(ParticleSet& p, int k) const;
  // Adds w * (v, a) to the sums, then moves to y0 + c * (v, a).
  void stage(ParticleSet& p, float w, float c, bool first) const;

  std::array<std::size_t, 3> x0_{}, v0_{}, sum_x_{}, sum_v_{};
};

}  // namespace forcelab
