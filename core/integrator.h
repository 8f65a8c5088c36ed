#pragma once
// Integrator: advances positions and velocities by one step. `evaluate` fills ax, ay, az for whatever state
// the particles hold when it is called (it may reorder the particles: integrators keep any saved state in
// registered columns, and never hold pointers into the columns across a call).
#include <functional>
#include <string_view>

#include "core/finish.h"
#include "core/particle_set.h"

namespace forcelab {

// evaluate(p, before, then): before(begin, end), where given, runs first on every particle, a chunk per
// thread, for an update of the state from each particle's own columns alone (leapfrog's opening kick and
// drift), and the evaluation checks its grid against the new positions in that same pass. then(begin,
// end) runs on each range of particles once its acceleration is final (Finish), for an update that needs
// nothing but each particle's own columns and changes no position.
using Evaluate = std::function<void(ParticleSet&, const Finish& before, const Finish& then)>;

class Integrator {
 public:
  virtual ~Integrator() = default;

  virtual std::string_view name() const = 0;
  // Registers the columns that hold stage states, if any.
  virtual void attach(ParticleSet&) {}
  // On entry ax, ay, az hold the acceleration at the current (x, v).
  virtual void advance(ParticleSet& p, float dt, const Evaluate& evaluate) = 0;
  // True when ax, ay, az on return hold the acceleration at the new state, so the next step reuses it.
  virtual bool ends_with_current_acceleration() const { return false; }
  // True when the last thing advance writes is its last evaluation's `then`: each particle's new state is
  // final as that evaluation finishes it (the run guard then scans it there, in cache).
  virtual bool ends_with_then() const { return false; }
};

}  // namespace forcelab
