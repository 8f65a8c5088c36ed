#pragma once
#include <cstdint>
#include <functional>

namespace forcelab {

// What the caller of ForceModel::compute does to particles [begin, end) once their acceleration is final:
// add the external accelerations, and an integrator's update that needs nothing but that particle's own
// columns. compute() calls it exactly once for every particle, from the thread that finished it (several
// at once, on disjoint ranges), once no part of the evaluation reads that particle's position or velocity
// any more: it may change velocities, but not positions, nor anything the model keeps of the evaluation.
using Finish = std::function<void(std::uint32_t begin, std::uint32_t end)>;

// A Finish with nothing to do.
inline void finish_nothing(std::uint32_t, std::uint32_t) {}

}  // namespace forcelab
