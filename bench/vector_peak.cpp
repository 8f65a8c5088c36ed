// BM_VectorPeak: how many float lanes per second this machine's vector units give for one operation
// (multiply, add, square root, divide) on the chosen SIMD target (`--simd`), on 1 and 2 threads: each
// thread runs 12 independent chains of that operation on whole vectors, enough to keep every unit busy
// through its latency. The ceiling that a pass's operation count is set against (docs/benchmarks.md).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "vector_peak.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>

#include <chrono>

#include <benchmark/benchmark.h>
#include <omp.h>

HWY_BEFORE_NAMESPACE();
namespace forcelab::bench::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr int kChains = 12;

// Runs `steps` steps of every chain and returns the lanes operated on. The chains start from sink's value
// and end in it, so that the compiler can neither drop them nor fold them (a start it knew could be a fixed
// point of the operation).
template <class Op>
double Chains(Op op, long steps, float& sink) {
  const hn::ScalableTag<float> d;
  hn::Vec<decltype(d)> a[kChains];
  for (int c = 0; c < kChains; ++c) a[c] = hn::Set(d, 1.5f + sink + 0.01f * float(c));
  for (long s = 0; s < steps; ++s)
#pragma GCC unroll 12
    for (int c = 0; c < kChains; ++c) a[c] = op(d, a[c]);
  for (int c = 0; c < kChains; ++c) sink += hn::GetLane(hn::SumOfLanes(d, a[c]));  // every lane lives
  return double(steps) * kChains * double(hn::Lanes(d));
}

// Lanes operated on by op 0 (two multiplies per step, by 1.5 and by 2/3, so the values stay bounded), 1
// (add), 2 (square root) or 3 (divide).
double LaneOps(int op, long steps, float& sink) {
  switch (op) {
    case 0:
      return 2.0 *
             Chains(
                 [](auto d, auto v) { return hn::Mul(hn::Mul(v, hn::Set(d, 1.5f)), hn::Set(d, 0.6666667f)); },
                 steps, sink);
    case 1:
      return Chains([](auto d, auto v) { return hn::Add(v, hn::Set(d, 1e-3f)); }, steps, sink);
    case 2:
      return Chains([](auto, auto v) { return hn::Sqrt(v); }, steps, sink);
    default:
      return Chains([](auto d, auto v) { return hn::Div(hn::Set(d, 2.0f), v); }, steps, sink);
  }
}

}  // namespace forcelab::bench::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab::bench {
namespace {

HWY_EXPORT(LaneOps);

// Args: operation (0 multiply, 1 add, 2 square root, 3 divide), threads. Counter lane_ops/s.
void BM_VectorPeak(benchmark::State& state) {
  const int op = int(state.range(0)), threads = int(state.range(1));
  const long steps = 20'000'000;
  double lanes = 0.0, seconds = 0.0;
  float sink = 0.0f;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads) reduction(+ : lanes, sink)
    lanes += HWY_DYNAMIC_DISPATCH(LaneOps)(op, steps, sink);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  benchmark::DoNotOptimize(sink);
  state.counters["lane_ops/s"] = lanes / seconds;
}

BENCHMARK(BM_VectorPeak)
    ->ArgNames({"op", "threads"})
    ->ArgsProduct({{0, 1, 2, 3}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace
}  // namespace forcelab::bench
#endif  // HWY_ONCE
