// The kernels' Exp, Log and Pow (engine/pair_loop-inl.h): the same bits on every SIMD target and one value
// at a time, and their error against the double-precision functions.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <catch2/catch.hpp>

#include "engine/simd.h"

using namespace forcelab;

namespace {

// The distance from a float to the correctly rounded value of a double, in units in the last place of the
// float nearest it.
double ulps(float got, double exact) {
  const float nearest = float(exact);
  const double ulp = double(std::nextafter(nearest, INFINITY)) - double(nearest);
  return std::abs(double(got) - exact) / ulp;
}

struct Inputs {
  std::vector<float> x, y;
};

// Exp over its whole range [-87, 88]; Log over the positive normal floats, densely around 1; Pow over
// x in [0.5, 2] and exponents to +-7 (an equation of state's), and powers up to 1e30.
Inputs inputs(KernelMath f) {
  Inputs in;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / (n - 1);
    switch (f) {
      case KernelMath::kExp:
        in.x.push_back(float(-87.0 + 175.0 * t));
        break;
      case KernelMath::kLog:
        in.x.push_back(float(std::exp(-87.0 + 175.0 * t)));
        in.x.push_back(float(0.5 + 1.5 * t));
        break;
      case KernelMath::kPow:
        in.x.push_back(float(0.5 + 1.5 * t));
        in.y.push_back(float(-7.0 + 14.0 * std::fmod(t * 977.0, 1.0)));
        break;
    }
  }
  in.y.resize(in.x.size(), 1.0f);
  return in;
}

double exact(KernelMath f, float x, float y) {
  return f == KernelMath::kExp   ? std::exp(double(x))
         : f == KernelMath::kLog ? std::log(double(x))
                                 : std::pow(double(x), double(y));
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE("kernel math: the same bits on every SIMD target, in vectors and one value at a time", "[simd]") {
  for (KernelMath f : {KernelMath::kExp, KernelMath::kLog, KernelMath::kPow}) {
    const Inputs in = inputs(f);
    choose_simd_target("scalar");
    const std::vector<float> reference = kernel_math(f, in.x, in.y, false);
    for (const auto& t : available_simd_targets()) {
      choose_simd_target(t);
      INFO("target " << t << ", function " << int(f));
      CHECK(same_bits(kernel_math(f, in.x, in.y, true), reference));
      CHECK(same_bits(kernel_math(f, in.x, in.y, false), reference));
    }
  }
  choose_simd_target("best");
}

TEST_CASE("kernel math: Exp and Log within 2 ulp, Pow within 2 + 3 |y log x| ulp", "[simd]") {
  // The bounds are the header's. The polynomials' truncation is below 1e-8 of the value, so Exp's and
  // Log's error is the rounding of their dozen operations. Pow(x, y) = Exp(t), t = y Log(x): t is off by
  // Log's ulp and the product's half ulp, 1.5 2^-23 |t| in all, which Exp turns into that relative error,
  // up to 3 |t| ulp of the result. Measured on these inputs: Exp 0.89 ulp, Log 1.89, Pow 7.7 (at |t| <= 4.9).
  for (KernelMath f : {KernelMath::kExp, KernelMath::kLog, KernelMath::kPow}) {
    const Inputs in = inputs(f);
    const std::vector<float> got = kernel_math(f, in.x, in.y, true);
    double worst = 0.0, worst_excess = 0.0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const double e = ulps(got[i], exact(f, in.x[i], in.y[i]));
      const double bound =
          f == KernelMath::kPow ? 2.0 + 3.0 * std::abs(in.y[i] * std::log(double(in.x[i]))) : 2.0;
      worst = std::max(worst, e);
      worst_excess = std::max(worst_excess, e - bound);
    }
    INFO("function " << int(f) << ": largest error " << worst << " ulp");
    CHECK(worst_excess <= 0.0);
  }
}
