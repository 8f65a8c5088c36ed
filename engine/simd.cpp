// The per-target probe: one function compiled for every target, returning which it was compiled for.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "engine/pair_loop-inl.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
std::int64_t compiled_target() {
  return HWY_TARGET;
}

// The kernels' Exp, Log or Pow (KernelMath) on this target's vectors, over n values (n a multiple of the
// lanes).
void kernel_math_lanes(int f, const float* x, const float* y, float* out, std::size_t n) {
  using D = hn::ScalableTag<float>;
  const D d;
  const std::size_t N = hn::Lanes(d);
  for (std::size_t i = 0; i < n; i += N) {
    const Lanes<D> a = hn::LoadU(d, x + i), b = hn::LoadU(d, y + i);
    const Lanes<D> r = f == 0 ? Exp(a) : f == 1 ? Log(a) : Pow(a, b);
    hn::StoreU(r.v, d, out + i);
  }
}
// The same one value at a time, as a kernel sees them with V = float.
void kernel_math_floats(int f, const float* x, const float* y, float* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[i] = f == 0 ? Exp(x[i]) : f == 1 ? Log(x[i]) : Pow(x[i], y[i]);
}
}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <stdexcept>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "engine/simd.h"

namespace forcelab {

HWY_EXPORT(compiled_target);
HWY_EXPORT(kernel_math_lanes);
HWY_EXPORT(kernel_math_floats);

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

std::vector<float> kernel_math(KernelMath f, const std::vector<float>& x, const std::vector<float>& y,
                               bool in_vectors) {
  if (y.size() != x.size()) throw std::invalid_argument("kernel_math: x and y differ in length");
  // Padded to a whole number of the widest vectors (16 floats), with 1s.
  const std::size_t n = x.size(), padded = (n + 15) / 16 * 16;
  std::vector<float> a(x), b(y), out(padded);
  a.resize(padded, 1.0f), b.resize(padded, 1.0f);
  (in_vectors ? HWY_DYNAMIC_DISPATCH(kernel_math_lanes) : HWY_DYNAMIC_DISPATCH(kernel_math_floats))(
      int(f), a.data(), b.data(), out.data(), padded);
  out.resize(n);
  return out;
}

std::string chosen_simd_target() {
  return target_name(HWY_DYNAMIC_DISPATCH(compiled_target)());
}

}  // namespace forcelab
#endif  // HWY_ONCE
