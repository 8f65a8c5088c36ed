#pragma once
// The SIMD target the pair loops run on. The pair loops are compiled once per target (Google Highway's
// foreach_target.h) and each evaluation calls the chosen one (HWY_DYNAMIC_DISPATCH). By default that is the
// best target the CPU supports; choose_simd_target() picks another, for tests, benchmarks and
// `forcelab --simd`. Every target gives the same bits (README "SIMD"), so the choice changes speed only.
#include <string>
#include <string_view>
#include <vector>

namespace forcelab {

// Names of the targets this build compiled, best first ("avx512", "avx2", "sse4", "scalar"; "neon" on Arm).
std::vector<std::string> compiled_simd_targets();
// The compiled targets this CPU supports, best first; the last is "scalar", except in a build for the build
// machine's CPU alone (FORCELAB_NATIVE), which compiles only its best target.
std::vector<std::string> available_simd_targets();
// Makes the pair loops run on the named target from now on; "best" (or "") restores the default. Throws
// InputError naming the available targets for a name that is unknown or that this CPU cannot run.
void choose_simd_target(std::string_view name);
// The target the pair loops run on now.
std::string chosen_simd_target();

// The kernels' math functions (engine/pair_loop-inl.h) on the chosen target, for tests: f(x[i]) or, for
// Pow, x[i]^y[i], computed in that target's vectors (in_vectors) or one value at a time as a kernel with
// V = float computes them. x and y have one length (y is read by Pow only).
enum class KernelMath { kExp, kLog, kPow };
std::vector<float> kernel_math(KernelMath f, const std::vector<float>& x, const std::vector<float>& y,
                               bool in_vectors);

}  // namespace forcelab
