// forcelab's benchmarks: full steps of each model on the seed scene, with the time of each phase, at every
// particle count and for 1 and 2 threads, side by side with the straightforward Algorithm 12 baseline
// (BM_Step, BM_BaselineStep); each phase on its own (BM_Phase). The ratios that the targets are about are
// measured in pairs of runs made one right after the other on pinned cores (time_in_pairs): thread
// scaling (BM_Threads), the baseline, sph and spring_mass (BM_Versus), 65,536 against 1,048,576 particles
// (BM_Linear), and the seed scene with one piece of work skipped against the scene in full (BM_Skip). The
// seed's block in a tank of boundary particles (BM_Walls) times the passes that only such a scene runs.
//
// Counters (per second of wall time): particles/s (particle-steps), pairs/s (neighbour pairs {i, j}, r <
// radius, summed over passes), candidates/s (the candidate pairs of every pass: see count_work), and the
// mean ms per step of each phase (grid, each model pass, integrate) from the run's own profile. Per model
// pass PHASE: PHASE_pairs/s, its pair terms per second (the pairs it meets over its own time; a pass named
// MODEL.walls meets the pairs across two kinds only, wcsph.pair those with a fluid particle, since it skips
// two boundary particles' (their terms add nothing it reads), the rest every pair), and neighbours, the
// pairs per particle (2 pairs / n) that explain two models' steps.
// sim_s_cost_ms: ms of wall time per simulated second at the model's own largest stable dt.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <omp.h>
#ifdef __linux__
#include <sched.h>
#endif

#include "baseline_sph.h"
#include "core/columns.h"
#include "core/diagnostics.h"
#include "core/plugin.h"
#include "engine/pair_kernel.h"
#include "engine/simd.h"
#include "engine/simulation.h"
#include "seed_scene.h"

using namespace forcelab;
using namespace forcelab::bench;

namespace {

constexpr double kDt = 0.0005;  // Table 6.2

// The step every benchmark takes: the seed's, or a model's own stable step of the scene's first state
// where that is shorter (the seed's 0.5 ms is within the stable steps of sph and spring_mass).
double step_dt(Simulation& sim) {
  return std::min(kDt, sim.stable_dt());
}

struct Work {
  // per pass; across: the pairs of two kinds; boundary: the pairs of two boundary particles
  double pairs = 0, across = 0, boundary = 0, candidates = 0;
};

// Neighbour pairs ({i, j}, r < radius, each once) and the candidate pairs a pass over the grid examines:
// each particle's forward ranges, one candidate at a time (a block pass also loads the lanes that pad a
// range to its 16-lane blocks, which are not counted; a listed pass on its list examines fewer).
Work count_work(const Simulation& sim) {
  const ParticleSet& p = sim.particles();
  const UniformGrid& g = sim.grid();
  const float r = sim.model().interaction_radius(), r2 = r * r;
  Work w;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    g.for_each_neighbour(p, i, r2, [&](std::uint32_t j, float, float, float, float) {
      w.pairs += j > i;
      w.across += j > i && p.kind(i) != p.kind(j);
      w.boundary += j > i && p.kind(i) != Kind::kFluid && p.kind(j) != Kind::kFluid;
    });
  for (std::uint32_t c = 0; c < std::uint32_t(g.cell_count()); ++c)
    for (std::uint32_t a = g.first(c); a < g.end(c); ++a)
      g.for_each_forward_range(c, a + 1, [&](std::uint32_t b, std::uint32_t e) { w.candidates += e - b; });
  return w;
}

// passes: over the pairs per step; 0 counts the model's phases called per timed step.
void report(benchmark::State& state, const Simulation& sim, const Profile& before, double passes,
            const Work& w, double stable_dt) {
  const double steps = double(state.iterations());
  const std::string prefix = std::string(sim.model().name()) + ".";
  // The pairs a pass of the model meets (see the counters above).
  auto met = [&](const std::string& phase) {
    return phase == prefix + "walls" ? w.across : phase == "wcsph.pair" ? w.pairs - w.boundary : w.pairs;
  };
  double pairs = w.pairs * passes;  // per step
  if (passes == 0.0) {
    for (const auto& ph : sim.profile().phases())
      if (ph.name.starts_with(prefix)) {
        const double calls = double(ph.calls - before.calls(ph.name)) / steps;
        passes += calls;
        pairs += calls * met(ph.name);
      }
  }
  const double n = double(sim.particles().size());
  state.counters["particles/s"] = benchmark::Counter(n * steps, benchmark::Counter::kIsRate);
  state.counters["pairs/s"] = benchmark::Counter(pairs * steps, benchmark::Counter::kIsRate);
  state.counters["candidates/s"] =
      benchmark::Counter(w.candidates * passes * steps, benchmark::Counter::kIsRate);
  state.counters["neighbours"] = 2.0 * w.pairs / n;
  double total = 0.0;
  for (const auto& ph : sim.profile().phases()) {
    const double s = ph.seconds - before.seconds(ph.name);
    state.counters[ph.name + "_ms"] = 1e3 * s / steps;
    total += s;
    if (ph.name.starts_with(prefix) && s > 0.0)
      state.counters[ph.name + "_pairs/s"] = met(ph.name) * double(ph.calls - before.calls(ph.name)) / s;
  }
  // Of 13: the first build, 2 warm-up and 10 timed steps (the baseline sorts on its own and builds none).
  if (sim.model().interaction_radius() > 0.0f) state.counters["grid_builds"] = double(sim.grid().builds());
  for (const auto& ph : sim.profile().phases())  // how often each of the model's passes ran, of 13
    if (ph.name.starts_with(prefix)) state.counters[ph.name + "_calls"] = double(ph.calls);
  if (stable_dt > 0.0) {
    state.counters["stable_dt_ms"] = 1e3 * stable_dt;
    state.counters["sim_s_cost_ms"] = 1e3 * total / steps / stable_dt;
  }
}

void step_bench(benchmark::State& state, const Scene& scene) {
  omp_set_num_threads(int(state.range(1)));
  Simulation sim = make_simulation(scene, registry(), make_particles(scene));
  const double dt = step_dt(sim);
  for (int s = 0; s < 2; ++s) sim.step(dt);  // warm-up: the first evaluation and every allocation
  const Profile before = sim.profile();
  for (auto _ : state) sim.step(dt);
  const double stable_dt = sim.model().max_stable_dt(sim.particles());
  report(state, sim, before, 0.0, count_work(sim), stable_dt);
}

void BM_Step(benchmark::State& state, const std::string& model) {
  step_bench(state, seed_scene(model, state.range(0)));
}

// The seed's block in a tank of boundary particles (bench/seed_scene.h): the passes of the walls.
void BM_Walls(benchmark::State& state, const std::string& model) {
  step_bench(state, seed_tank_scene(model, state.range(0)));
}

// The seed scene run by the straightforward Algorithm 12 (bench/baseline_sph.h), compiled for the chosen
// SIMD target or, with Portable::kYes, for the build's own flags.
Simulation baseline_simulation(const Scene& scene,
                               BaselineSph::Portable portable = BaselineSph::Portable::kNo) {
  const External e = external_of(scene);
  return Simulation(make_particles(scene),
                    std::make_unique<BaselineSph>(scene.model_parameters, e.box_min, e.box_max, portable),
                    registry().find_integrator("leapfrog")->make({}), e);
}

// Seconds per step of steps 3 to 12 of a fresh simulation, on the benchmark's own clock (the paired
// benchmarks time several runs per iteration).
double time_steps(Simulation& sim) {
  const double dt = step_dt(sim);
  for (int s = 0; s < 2; ++s) sim.step(dt);
  const auto start = std::chrono::steady_clock::now();
  for (int s = 0; s < 10; ++s) sim.step(dt);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 10.0;
}

// Runs f with thread t of each OpenMP team on cores[t] (a core of the process), then restores the
// threads' affinity. Without sched_setaffinity (not Linux) it runs f where the threads are.
template <class F>
double on_cores(const std::vector<int>& cores, F&& f) {
#ifdef __linux__
  cpu_set_t all;
  sched_getaffinity(0, sizeof all, &all);
  auto pin = [&](bool to_core) {
#pragma omp parallel num_threads(2)
    {
      cpu_set_t one;
      CPU_ZERO(&one);
      CPU_SET(cores[std::size_t(omp_get_thread_num()) % cores.size()], &one);
      sched_setaffinity(0, sizeof(cpu_set_t), to_core ? &one : &all);
    }
  };
  pin(true);
  const double seconds = f();
  pin(false);
  return seconds;
#else
  (void)cores;
  return f();
#endif
}

// The first two cores this process may run on (the same core twice on a machine with one).
std::vector<int> two_cores() {
  std::vector<int> cores;
#ifdef __linux__
  cpu_set_t all;
  sched_getaffinity(0, sizeof all, &all);
  for (int c = 0; c < CPU_SETSIZE && cores.size() < 2; ++c)
    if (CPU_ISSET(c, &all)) cores.push_back(c);
#endif
  while (cores.size() < 2) cores.push_back(cores.empty() ? 0 : cores[0]);
  return cores;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.empty() ? 0.0 : v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// What makes a fresh simulation of a scene (which must outlive it).
std::function<Simulation()> maker(const Scene& scene) {
  return [&scene] { return make_simulation(scene, registry(), make_particles(scene)); };
}

// One run of a paired benchmark: a fresh simulation timed on a number of threads, thread t on cores[t].
struct Run {
  int threads;
  std::vector<int> cores;
  std::function<Simulation()> make;
};

// Times each run once per iteration, one right after the other in an order that rotates from one iteration
// to the next, so that the runs of an iteration see the same machine: ratios taken within iterations do
// not depend on what else the machine ran meanwhile. Returns seconds per step, [run][iteration]; `after`
// (if given) sees each run's simulation once it has been timed.
std::vector<std::vector<double>> time_in_pairs(
    benchmark::State& state, const std::vector<Run>& runs,
    const std::function<void(std::size_t, const Simulation&)>& after = {}) {
  std::vector<std::vector<double>> t(runs.size());
  std::size_t iteration = 0;
  for (auto _ : state) {
    double total = 0.0;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const std::size_t r = (iteration + k) % runs.size();
      omp_set_num_threads(runs[r].threads);
      const double seconds = on_cores(runs[r].cores, [&] {
        Simulation sim = runs[r].make();
        const double per_step = time_steps(sim);
        if (after) after(r, sim);
        return per_step;
      });
      t[r].push_back(seconds);
      total += seconds;
    }
    state.SetIterationTime(total);
    ++iteration;
  }
  return t;
}

// The median over the iterations of a[i] / b[i].
double median_ratio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> r;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) r.push_back(a[i] / b[i]);
  return median(r);
}

// Thread scaling, measured where the two cores are alike. On a shared machine either core can run slower
// than the other for seconds at a time (its host core busy with other work: loops that stream through the
// caches then took 1.5 to 2.6x as long on it in a pinned probe), and a 2-thread step, whose threads take
// equal shares, waits for the slower core. Each iteration times the same 10 steps (3 to 12, from a fresh
// simulation) three times, one right after the other in a rotating order: on 1 thread pinned to each of the
// two cores, and on 2 threads, one pinned to each. An iteration counts where its two 1-thread times agree
// within 10% (one core of this machine ran spring_mass 6 to 7% slower than the other for the minutes of a
// run: a window of 5% kept no iteration of spring_mass at 524,288 in a run of 9). Counters: speedup = the
// median over those iterations of their mean 1-thread time / their 2-thread time, which the 2-thread step,
// waiting for the slower core, can only understate as the two differ; alike = the fraction of iterations that
// count; ms_1_thread, ms_2_threads: medians over them (speedup 0 where none does).
void BM_Threads(benchmark::State& state, const std::string& model) {
  const Scene scene = seed_scene(model, state.range(0));
  const std::vector<int> c = two_cores();
  const auto make = maker(scene);
  // A 1-thread run's idle worker goes to the other core, where its spinning costs the run nothing.
  const auto t = time_in_pairs(state, {{1, {c[0], c[1]}, make}, {1, {c[1], c[0]}, make}, {2, c, make}});
  std::vector<double> one, two, speedup;
  for (std::size_t i = 0; i < t[2].size(); ++i) {
    if (std::max(t[0][i], t[1][i]) > 1.10 * std::min(t[0][i], t[1][i])) continue;
    one.push_back(0.5 * (t[0][i] + t[1][i])), two.push_back(t[2][i]), speedup.push_back(one.back() / t[2][i]);
  }
  state.counters["speedup"] = median(speedup);
  state.counters["alike"] = double(speedup.size()) / double(t[2].size());
  state.counters["ms_1_thread"] = 1e3 * median(one);
  state.counters["ms_2_threads"] = 1e3 * median(two);
}

// The seed scene at 524,288 particles with one option changed, in pairs with the scene in full (see
// time_in_pairs): what a step saves when the scene does not need a piece of work (for spring_mass's skin,
// which its scene has by default, what the step loses without it). Counters: saving = 1 -
// the median over the iterations of changed / full time; ms_full, ms_changed: the medians; grid_builds
// and <pass>_calls (how often each of the model's passes ran) of the changed scene's run.
void BM_Skip(benchmark::State& state, const std::string& model, const std::string& override_text) {
  const Scene full = seed_scene(model, state.range(0)),
              changed = seed_scene(model, state.range(0), {override_text});
  const int threads = int(state.range(1));
  const std::vector<int> cores = two_cores();
  double builds = 0.0;
  std::vector<std::pair<std::string, double>> calls;
  const auto t = time_in_pairs(state, {{threads, cores, maker(full)}, {threads, cores, maker(changed)}},
                               [&](std::size_t run, const Simulation& sim) {
                                 if (run != 1) return;
                                 builds = double(sim.grid().builds());
                                 calls.clear();
                                 for (const auto& ph : sim.profile().phases())
                                   if (ph.name.starts_with(model + "."))
                                     calls.emplace_back(ph.name + "_calls", double(ph.calls));
                               });
  state.counters["saving"] = 1.0 - median_ratio(t[1], t[0]);
  state.counters["ms_full"] = 1e3 * median(t[0]);
  state.counters["ms_changed"] = 1e3 * median(t[1]);
  state.counters["grid_builds"] = builds;
  for (const auto& [name, value] : calls) state.counters[name] = value;
}

// Each phase on its own, on the seed scene's particles after two steps, on a grid with the scene's skin:
// "grid" (a full build: cell index, counting sort, reorder), "cell_check" (what a step pays instead when the
// cells still hold, UniformGrid::update finding no reason to build: the whole scan, the check's worst
// case), "model" (the model's passes, split in the counters),
// "external" (gravity and walls, which a step does as it finishes each particle), "integrate" (the
// integrator's own arithmetic, with an evaluation that only runs its updates: leapfrog's opening kick and
// drift, and its closing kick),
// "guard" (the run guard's pass over the state, scan_state), "energy" (the sums of the guard's energy check,
// which runs every Simulation::kEnergyEvery steps; for the models that have a potential energy).
void BM_Phase(benchmark::State& state, const std::string& model, const std::string& phase) {
  omp_set_num_threads(int(state.range(1)));
  const Scene scene = seed_scene(model, state.range(0));
  Simulation sim = make_simulation(scene, registry(), make_particles(scene));
  const double dt = step_dt(sim);
  for (int s = 0; s < 2; ++s) sim.step(dt);
  ParticleSet p = sim.particles();
  const Registry reg = registry();
  auto m = reg.find_model(model)->make(scene.model_parameters);
  auto integrator = reg.find_integrator("leapfrog")->make({});
  m->attach(p);
  const External e = external_of(scene);
  UniformGrid grid = sim.grid();
  grid.build(p);
  Profile profile;
  const Evaluate nothing = [](ParticleSet& q, const Finish& before, const Finish& then) {
    if (before) finish_in_chunks(q.size(), before);
    if (then) finish_in_chunks(q.size(), then);
  };
  for (auto _ : state) {
    if (phase == "grid")
      grid.build(p);
    else if (phase == "cell_check")
      benchmark::DoNotOptimize(grid.update(p));
    else if (phase == "model")
      m->compute(p, grid, profile, finish_nothing);
    else if (phase == "guard")
      benchmark::DoNotOptimize(scan_state(p));
    else if (phase == "energy") {
      benchmark::DoNotOptimize(m->potential_energy(p, grid));
      benchmark::DoNotOptimize(external_potential_energy(p, e, m->particle_mass()));
      benchmark::DoNotOptimize(measure(p, m->particle_mass()));
    } else if (phase == "external")
      add_external(p, e);
    else
      integrator->advance(p, float(dt), nothing);
  }
  state.counters["particles/s"] =
      benchmark::Counter(double(p.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
  for (const auto& ph : profile.phases())
    state.counters[ph.name + "_ms"] = 1e3 * ph.seconds / double(ph.calls);
}

void BM_BaselineStep(benchmark::State& state) {
  omp_set_num_threads(int(state.range(1)));
  Simulation sim = baseline_simulation(seed_scene(std::string("sph"), state.range(0)));
  const double dt = step_dt(sim);
  for (int s = 0; s < 2; ++s) sim.step(dt);
  const Profile before = sim.profile();
  for (auto _ : state) sim.step(dt);
  report(state, sim, before, 2.0, Work{}, 0.0);
}

// The seed's comparison, measured in pairs (see time_in_pairs): each iteration times the same 10 steps
// (3 to 12, from a fresh simulation) with the baseline compiled for the chosen SIMD target, the baseline
// compiled portably, the model it reimplements (sph) and every other model, one right after the other, on
// the same cores (thread t pinned to core t; on 1 thread, the same core). Counters, medians over the
// iterations: speedup = the own target's baseline time / sph time; speedup_portable = the portable
// baseline's time / sph time; sph_per_<model> = sph time / that model's time; ms_baseline,
// ms_baseline_portable, ms_<model>.
void BM_Versus(benchmark::State& state) {
  const std::string base("sph");
  std::vector<std::string> models = {base};
  for (const auto& m : registry().models())
    if (m.name != base) models.push_back(m.name);
  std::vector<Scene> scenes;
  for (const auto& m : models) scenes.push_back(seed_scene(m, state.range(0)));
  const int threads = int(state.range(1));
  const std::vector<int> cores = two_cores();  // on 1 thread, the idle worker's core is the second
  std::vector<Run> runs = {
      {threads, cores, [&] { return baseline_simulation(scenes[0]); }},
      {threads, cores, [&] { return baseline_simulation(scenes[0], BaselineSph::Portable::kYes); }}};
  const std::size_t first_model = runs.size();
  for (const auto& scene : scenes) runs.push_back({threads, cores, maker(scene)});
  const auto t = time_in_pairs(state, runs);
  const auto& sph = t[first_model];
  state.counters["speedup"] = median_ratio(t[0], sph);
  state.counters["speedup_portable"] = median_ratio(t[1], sph);
  state.counters["ms_baseline"] = 1e3 * median(t[0]);
  state.counters["ms_baseline_portable"] = 1e3 * median(t[1]);
  for (std::size_t m = 0; m < models.size(); ++m) {
    state.counters["ms_" + models[m]] = 1e3 * median(t[first_model + m]);
    if (m > 0) state.counters[base + "_per_" + models[m]] = median_ratio(sph, t[first_model + m]);
  }
}

// Linearity in N, measured in pairs (see time_in_pairs): each iteration times the same 10 steps at 65,536
// and at 1,048,576 particles, one right after the other on the same pinned cores, so that both see the same
// machine. Counters: ratio = the median over the iterations of the ns per particle-step at 1,048,576 over
// that at 65,536 (the target: at most 1.3); ns_65536, ns_1048576: the medians; pairs_ratio: the neighbour
// pairs per particle at 1,048,576 over those at 65,536 after the timed steps (count_work), how much more
// work a particle's step holds there.
void BM_Linear(benchmark::State& state, const std::string& model) {
  const Scene small = seed_scene(model, 65536), large = seed_scene(model, 1048576);
  const int threads = int(state.range(0));
  const std::vector<int> cores = two_cores();
  double pairs[2] = {0.0, 0.0};
  const auto t = time_in_pairs(state, {{threads, cores, maker(small)}, {threads, cores, maker(large)}},
                               [&](std::size_t run, const Simulation& sim) {
                                 if (pairs[run] == 0.0)
                                   pairs[run] = count_work(sim).pairs / double(sim.particles().size());
                               });
  std::vector<double> ns_small, ns_large;
  for (double s : t[0]) ns_small.push_back(1e9 * s / 65536.0);
  for (double s : t[1]) ns_large.push_back(1e9 * s / 1048576.0);
  state.counters["ratio"] = median_ratio(ns_large, ns_small);
  state.counters["ns_65536"] = median(ns_small);
  state.counters["ns_1048576"] = median(ns_large);
  state.counters["pairs_ratio"] = pairs[1] / pairs[0];
}

std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// Every run starts from the scene's initial state and times the same steps (3 to 12), so runs and
// repetitions measure the same work: the water compresses as it falls, and its neighbour counts with it.
void configure(benchmark::internal::Benchmark* b) {
  b->ArgNames({"particles", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);
  for (long n : particle_counts()) b->Args({n, 1})->Args({n, 2});
}

// Whether the model has a potential energy (on its test scene).
bool has_potential_energy(const ModelEntry& m) {
  const Scene scene = parse_scene(m.testing.scene, m.name + " test scene",
                                  {"simulation.model=\"" + m.name + "\""}, registry());
  return make_simulation(scene, registry(), make_particles(scene)).energy().has_value();
}

// The benchmarks of every registered model.
void register_benchmarks() {
  for (const auto& m : registry().models())
    configure(benchmark::RegisterBenchmark(("BM_Step/" + m.name).c_str(), BM_Step, m.name));
  configure(benchmark::RegisterBenchmark(("BM_BaselineStep/" + std::string("sph")).c_str(), BM_BaselineStep));
  for (const auto& m : registry().models())
    if (m.make(defaults_of(m.parameters))->supports(Kind::kBoundary))
      benchmark::RegisterBenchmark(("BM_Walls/" + m.name).c_str(), BM_Walls, m.name)
          ->ArgNames({"particles", "threads"})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(10)
          ->Args({524288, 2});
  // More iterations per repetition where one takes milliseconds, fewer where it takes seconds.
  for (const auto& m : registry().models())
    for (long n : particle_counts())
      benchmark::RegisterBenchmark(("BM_Threads/" + m.name).c_str(), BM_Threads, m.name)
          ->ArgNames({"particles"})
          ->Arg(n)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime()
          ->Iterations(std::clamp<long>(30 * 65536 / n, 3, 60));
  for (const auto& m : registry().models())
    benchmark::RegisterBenchmark(("BM_Linear/" + m.name).c_str(), BM_Linear, m.name)
        ->ArgNames({"threads"})
        ->Arg(1)
        ->Arg(2)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(10);
  for (long n : particle_counts())
    benchmark::RegisterBenchmark("BM_Versus/seed", BM_Versus)
        ->ArgNames({"particles", "threads"})
        ->Args({n, 1})
        ->Args({n, 2})
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(std::clamp<long>(10 * 65536 / n, 3, 20));
  for (const auto& m : registry().models()) {
    const bool energy = has_potential_energy(m);
    for (const char* phase : {"grid", "cell_check", "model", "external", "integrate", "guard", "energy"}) {
      if (std::string_view(phase) == "energy" && !energy) continue;
      const std::string name = "BM_Phase/" + m.name + "/" + phase;
      auto* ph = benchmark::RegisterBenchmark(name.c_str(), BM_Phase, m.name, std::string(phase));
      ph->ArgNames({"particles", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
      for (long n : particle_counts()) ph->Args({n, 1})->Args({n, 2});
    }
  }
  for (const auto& m : registry().models())
    for (const auto& override_text : m.testing.skips)
      benchmark::RegisterBenchmark(("BM_Skip/" + m.name + "/" + override_text).c_str(), BM_Skip, m.name,
                                   override_text)
          ->ArgNames({"particles", "threads"})
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime()
          ->Iterations(5)
          ->Args({524288, 2});
}

}  // namespace

int main(int argc, char** argv) {
  // --simd NAME and --plugin PATH (or --simd=NAME, --plugin=PATH), as forcelab's own options; taken out of
  // argv before Google Benchmark reads the rest.
  int kept = 1;
  std::vector<std::string> plugins;
  for (int a = 1; a < argc; ++a) {
    const std::string_view arg = argv[a];
    try {
      if (arg == "--simd" && a + 1 < argc)
        choose_simd_target(argv[++a]);
      else if (arg.starts_with("--simd="))
        choose_simd_target(arg.substr(7));
      else if (arg == "--plugin" && a + 1 < argc)
        plugins.emplace_back(argv[++a]);
      else if (arg.starts_with("--plugin="))
        plugins.emplace_back(arg.substr(9));
      else
        argv[kept++] = argv[a];
    } catch (const std::exception& e) {
      std::fprintf(stderr, "forcelab_bench: %s\n", e.what());
      return 2;
    }
  }
  argc = kept;
  try {
    load_plugins(plugins, registry());
    register_benchmarks();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcelab_bench: %s\n", e.what());
    return 2;
  }
  benchmark::AddCustomContext("cpu_model", cpu_name());
  benchmark::AddCustomContext("omp_max_threads", std::to_string(omp_get_max_threads()));
  benchmark::AddCustomContext("simd_target", chosen_simd_target());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
