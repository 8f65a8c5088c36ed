#include "core/profile.h"

namespace forcelab {

void Profile::add(std::string_view phase, double seconds, long calls) {
  for (auto& p : phases_)
    if (p.name == phase) {
      p.seconds += seconds;
      p.calls += calls;
      return;
    }
  phases_.push_back({std::string(phase), seconds, calls});
}

double Profile::seconds(std::string_view phase) const {
  for (const auto& p : phases_)
    if (p.name == phase) return p.seconds;
  return 0.0;
}

long Profile::calls(std::string_view phase) const {
  for (const auto& p : phases_)
    if (p.name == phase) return p.calls;
  return 0;
}

}  // namespace forcelab
