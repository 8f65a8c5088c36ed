#pragma once
// symplectic_euler: v += a dt, then x += v dt with the new velocity. First order, symplectic: stable on an
// undamped oscillator for w dt < 2.
#include "core/integrator.h"

namespace forcelab {

class SymplecticEuler final : public Integrator {
 public:
  static constexpr std::string_view kName = "symplectic_euler";
  std::string_view name() const override { return kName; }
  void advance(ParticleSet& p, float dt, const Evaluate& evaluate) override;
};

}  // namespace forcelab
