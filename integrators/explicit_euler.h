#pragma once
// explicit_euler: x += v dt, v += a dt, both from the state at the start of the step. First order; unstable
// for any dt on an undamped oscillator (the energy grows by (1 + w^2 dt^2) per step).
#include "core/integrator.h"

namespace forcelab {

class ExplicitEuler final : public Integrator {
 public:
  static constexpr std::string_view kName = "explicit_euler";
  std::string_view name() const override { return kName; }
  void advance(ParticleSet& p, float dt, const Evaluate& evaluate) override;
};

}  // namespace forcelab
