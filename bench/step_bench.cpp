// Full steps of each model on the seed scene (scenes/seed_water.toml) at several particle counts: the block
// shrinks inside the same box, at the same spacing. Counter: particles/s (particle-steps per second).
#include <array>
#include <string>

#include <benchmark/benchmark.h>

#include "core/scene.h"

using namespace forcelab;

namespace {

Simulation seed_simulation(const std::string& model, const std::array<int, 3>& shape) {
  const Registry reg = builtin_registry();
  const Scene scene = load_scene(std::string(FORCELAB_SOURCE_DIR) + "/scenes/seed_water.toml",
                                 {"simulation.model=\"" + model + "\"",
                                  "block.0.count=[" + std::to_string(shape[0]) + "," +
                                      std::to_string(shape[1]) + "," + std::to_string(shape[2]) + "]"},
                                 reg);
  return make_simulation(scene, reg, make_particles(scene));
}

std::array<int, 3> shape_of(long n) {
  switch (n) {
    case 16384:
      return {32, 16, 32};
    case 65536:
      return {64, 16, 64};
    case 262144:
      return {128, 32, 64};
    default:
      return {128, 64, 64};  // 524,288: the seed scene
  }
}

void BM_Step(benchmark::State& state, const std::string& model) {
  Simulation sim = seed_simulation(model, shape_of(state.range(0)));
  sim.step(0.0005);  // warm-up: the first evaluation and every allocation
  for (auto _ : state) sim.step(0.0005);
  state.counters["particles/s"] = benchmark::Counter(
      double(sim.particles().size()) * double(state.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

int main(int argc, char** argv) {
  for (const char* model : {"sph", "spring_mass"}) {
    auto* b =
        benchmark::RegisterBenchmark((std::string("BM_Step/") + model).c_str(), BM_Step, std::string(model));
    b->ArgName("particles")->Unit(benchmark::kMillisecond)->UseRealTime();
    for (long n : {16384, 65536, 262144, 524288}) b->Arg(n);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
