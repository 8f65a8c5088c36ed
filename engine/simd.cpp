// The per-target probe: one function compiled for every target, returning which it was compiled for.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
std::int64_t compiled_target() {
  return HWY_TARGET;
}
}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "engine/simd.h"

namespace forcelab {

HWY_EXPORT(compiled_target);

namespace {

// Every target this build compiled, best (lowest bit) first.
std::vector<std::int64_t> compiled_bits() {
  std::vector<std::int64_t> bits;
  for (std::int64_t t = HWY_TARGETS; t != 0; t &= t - 1) bits.push_back(t & -t);
  return bits;
}

std::string target_name(std::int64_t bit) {
  switch (bit) {
    case HWY_AVX3:
      return "avx512";
    case HWY_AVX3_DL:
      return "avx512dl";
    case HWY_AVX2:
      return "avx2";
    case HWY_SSE4:
      return "sse4";
    case HWY_SSSE3:
      return "ssse3";
    case HWY_NEON:
      return "neon";
    case HWY_EMU128:
    case HWY_SCALAR:
      return "scalar";
    default: {
      std::string name = hwy::TargetName(bit);
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
      return name;
    }
  }
}

bool supported(std::int64_t bit) {
  return (bit & (HWY_SCALAR | HWY_EMU128)) != 0 || (hwy::SupportedTargets() & bit) != 0;
}

}  // namespace

std::vector<std::string> compiled_simd_targets() {
  std::vector<std::string> names;
  for (std::int64_t bit : compiled_bits()) names.push_back(target_name(bit));
  return names;
}

std::vector<std::string> available_simd_targets() {
  std::vector<std::string> names;
  for (std::int64_t bit : compiled_bits())
    if (supported(bit)) names.push_back(target_name(bit));
  return names;
}

void choose_simd_target(std::string_view name) {
  if (name.empty() || name == "best") {
    hwy::GetChosenTarget().Update(hwy::SupportedTargets());
    return;
  }
  for (std::int64_t bit : compiled_bits())
    if (target_name(bit) == name && supported(bit)) {
      // Only this target (and the scalar fallback, which Update always adds) is eligible from now on.
      hwy::GetChosenTarget().Update(bit);
      return;
    }
  throw InputError(fmt::format("--simd {}: not a SIMD target of this build and CPU (available: {})", name,
                               fmt::join(available_simd_targets(), ", ")));
}

std::string chosen_simd_target() {
  return target_name(HWY_DYNAMIC_DISPATCH(compiled_target)());
}

}  // namespace forcelab
#endif  // HWY_ONCE
