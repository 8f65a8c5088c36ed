#pragma once
// leapfrog: velocity Verlet in kick-drift-kick form,
//   v += a(x) dt/2;  x += v dt;  a = a(x, v);  v += a dt/2.
// Second order, symplectic, one evaluation per step: the acceleration at the end of a step is the one the
// next step starts with. Velocity-dependent forces are evaluated at the half-step velocity.
#include "core/integrator.h"

namespace forcelab {

class Leapfrog final : public Integrator {
 public:
  static constexpr std::string_view kName = "leapfrog";
  std::string_view name() const override { return kName; }
  void advance(ParticleSet& p, float dt, const Evaluate& evaluate) override;
  bool ends_with_current_acceleration() const override { return true; }
  bool ends_with_then() const override { return true; }  // the closing kick
};

}  // namespace forcelab
