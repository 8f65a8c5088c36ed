#pragma once
// Profile: wall time per named phase of a step (grid, each model pass, integrate), accumulated
// over a run. A handful of phases, looked up by name once per phase per step: never inside a pair loop.
#include <chrono>
#include <string>
#include <string_view>
#include <vector>

namespace forcelab {

class Profile {
 public:
  struct Phase {
    std::string name;
    double seconds = 0.0;
    long calls = 0;
  };

  // Adds the seconds to the phase, and `calls` to its count of calls.
  void add(std::string_view phase, double seconds, long calls = 1);
  const std::vector<Phase>& phases() const { return phases_; }
  double seconds(std::string_view phase) const;  // 0 for a phase never timed
  long calls(std::string_view phase) const;      // 0 for a phase never timed

 private:
  std::vector<Phase> phases_;  // in first-timed order
};

// Times a scope and adds it to a profile phase, as one call of it or (kGoesOn) as more of a call timed
// already.
class ScopedTimer {
 public:
  static constexpr bool kGoesOn = false;
  ScopedTimer(Profile& profile, std::string_view phase, bool new_call = true)
      : profile_(profile),
        phase_(phase),
        calls_(new_call ? 1 : 0),
        start_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() {
    profile_.add(phase_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(),
                 calls_);
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  Profile& profile_;
  std::string_view phase_;
  long calls_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace forcelab
