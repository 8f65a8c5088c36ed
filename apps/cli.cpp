// forcelab's command line (apps/cli.h).
//   forcelab [--simd NAME] [--plugin PATH.so]... [--version] COMMAND ...
//   forcelab list
//   forcelab check MODEL
//   forcelab run SCENE.toml [--model NAME] [--integrator NAME] [--steps N] [--dt S] [--threads N]
//                [--set KEY=VALUE]... [--init FILE.csv] [--diagnostics FILE.csv] [--dump FILE.csv]
//                [--timing FILE.csv] [--vtk DIR [--every K]] [--probes FILE.csv [--probe-every K]]
//                [--checkpoint FILE [--checkpoint-every K]]
//   forcelab resume FILE [--steps N] [--allow-different-build] [the output options of run]
//   forcelab sweep [--case NAME]... [--model NAME]... [--full] [--own] [--set KEY=VALUE]...
//                  [--out FILE.csv] [--curves FILE.csv] [--scenes DIR] [--threads N]
//   forcelab stability [--model NAME]... [--integrator NAME]... [--stiffness K]... [--own] [--out DIR]
//                      [--scenes DIR] [--scene FILE [--set KEY=VALUE]...] [--duration-factor F] [--threads N]
// Exit codes: 0 success, 1 a failed check, 2 bad input (one line on stderr naming file, key and value), 3
// numerical failure, 130 and 143 a run stopped by SIGINT and SIGTERM.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <omp.h>
#include <CLI/CLI.hpp>

#include "apps/cli.h"
#include "core/csv_io.h"
#include "core/diagnostics.h"
#include "core/error.h"
#include "core/overrides.h"
#include "core/plugin.h"
#include "core/progress.h"
#include "core/ranks.h"
#include "core/registry.h"
#include "core/scene.h"
#include "core/vtk_io.h"
#include "engine/checkpoint.h"
#include "engine/probes.h"
#include "engine/simd.h"
#include "engine/simulation.h"
#include "validation/conformance.h"
#include "validation/stability.h"
#include "validation/sweep.h"

namespace forcelab {

const char* version() {
  return FORCELAB_VERSION;
}

namespace {

struct RunOptions {
  std::string scene;
  std::string model, integrator, steps, dt;
  int threads = 0;
  std::vector<std::string> sets;
  std::string init, diagnostics, dump, timing, vtk, probes;
  long every = 1;
  long probe_every = 1;
  std::string checkpoint;     // write the state here at the end, and every checkpoint_every steps
  long checkpoint_every = 0;  // 0: at the end (and on an interrupt) only
  // resume: the checkpoint to continue from, and whether one from another build may be.
  std::string from;
  bool allow_different_build = false;
};

// The signal that asked the run to stop (SIGINT or SIGTERM), 0 while none has.
volatile std::sig_atomic_t stop_signal = 0;
extern "C" void ask_to_stop(int signal) {
  stop_signal = signal;
}

// For its lifetime, SIGINT and SIGTERM ask the run to stop after its current step instead of ending the
// process.
class StopOnSignals {
 public:
  StopOnSignals() {
    stop_signal = 0;
    struct sigaction a {};
    a.sa_handler = ask_to_stop;
    sigemptyset(&a.sa_mask);
    sigaction(SIGINT, &a, &old_int_);
    sigaction(SIGTERM, &a, &old_term_);
  }
  ~StopOnSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

template <class Entry>
void list_entries(const char* kind, const std::vector<Entry>& entries) {
  for (const auto& e : entries) {
    fmt::print("{} {}: {}\n", kind, e.name, e.description);
    for (const auto& p : e.parameters)
      fmt::print("  {:<16} default {:<10g} {:<9} range {:<12} {}\n", p.name, p.default_value, p.unit,
                 p.range_text(), p.description);
  }
}

void list(const Registry& registry) {
  for (const auto& m : registry.models()) {
    list_entries("model", std::vector<ModelEntry>{m});
    const ModelTesting& t = m.testing;
    const std::vector<std::string> cases = cases_of(m.name);
    fmt::print("  stability map: {} {}; validation cases: {}\n", t.stiffness.empty() ? "-" : t.stiffness,
               fmt::join(stability_stiffnesses(m.name, registry), ", "),
               cases.empty() ? "none" : fmt::format("{}", fmt::join(cases, ", ")));
  }
  fmt::print("\n");
  list_entries("integrator", registry.integrators());
}

// steps: those this process ran (a resumed run's, after its checkpoint).
void summarise(const Simulation& sim, long steps, double seconds, const std::string& timing_path) {
  // A distributed run's traffic over every rank; its phases are rank 0's.
  std::array<std::int64_t, 5> traffic{};
  std::array<double, 2> own{}, most{};  // own particles, communication seconds: the sum and the largest
  if (const Decomposition* d = sim.decomposition()) {
    traffic = {std::int64_t(d->migrated()), std::int64_t(d->ghosts_sent()),
               std::int64_t(d->halo().bytes_sent), std::int64_t(d->halo().messages_sent),
               std::int64_t(d->exchange_bytes())};
    sum_over_ranks(traffic);
    own = most = {double(d->own_end() - d->own_begin()), d->halo().seconds + d->exchange_seconds()};
    max_over_ranks(most);
  }
  if (rank() != 0) return;
  const double per = steps > 0 ? 1e3 / double(steps) : 0.0;
  fmt::print(
      "{} steps of {} particles, model {}, integrator {}, {} threads{}, simd {}: {:.3f} ms/step ({:.3f} s)\n",
      steps, sim.particle_count(), sim.model().name(), sim.integrator().name(), omp_get_max_threads(),
      sim.distributed() ? fmt::format(" x {} ranks", rank_count()) : "", chosen_simd_target(), seconds * per,
      seconds);
  if (sim.model().interaction_radius() > 0.0f)
    fmt::print("  grid rebuilds: {} (skin {:g} of the interaction radius)\n", sim.grid().builds(),
               sim.grid().skin() / sim.model().interaction_radius());
  if (sim.distributed()) {
    // per step, over every rank: the halo's bytes and messages, the migrants and the ghosts' copies
    const double n = double(std::max(1L, steps)), k = rank_count();
    fmt::print(
        "  {} ranks, per step: halo {:.3g} MB in {:.3g} messages; at builds {:.3g} MB, {:.3g} particles "
        "migrated, {:.3g} ghost copies sent; imbalance (most own particles over the mean) {:.3f} at the "
        "end; communication {:.1f}% of rank 0's time ({:.1f}% at most on a rank)\n",
        k, double(traffic[2]) / 1e6 / n, double(traffic[3]) / n, double(traffic[4]) / 1e6 / n,
        double(traffic[0]) / n, double(traffic[1]) / n, most[0] / (double(sim.particle_count()) / k),
        seconds > 0 ? 100.0 * own[1] / seconds : 0.0, seconds > 0 ? 100.0 * most[1] / seconds : 0.0);
  }
  // Peak resident memory of the whole process (setup included), as the kernel accounts it.
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double peak = double(usage.ru_maxrss) * 1024.0;
  fmt::print("  peak memory {:.1f} MiB ({:.0f} bytes per particle)\n", peak / (1024.0 * 1024.0),
             peak / double(std::max<std::size_t>(1, sim.particle_count())));
  double phased = 0.0;
  for (const auto& ph : sim.profile().phases()) {
    fmt::print("  {:<22} {:9.3f} ms/step  {:5.1f}%\n", ph.name, ph.seconds * per,
               seconds > 0 ? 100.0 * ph.seconds / seconds : 0.0);
    phased += ph.seconds;
  }
  if (!timing_path.empty()) {
    const OutputFile f = open_output(timing_path);
    fmt::print(f.get(), "model,integrator,particles,steps,phase,seconds,ms_per_step\n");
    auto row = [&](const std::string& phase, double s) {
      fmt::print(f.get(), "{},{},{},{},{},{:.9g},{:.9g}\n", sim.model().name(), sim.integrator().name(),
                 sim.particle_count(), steps, phase, s, s * per);
    };
    for (const auto& ph : sim.profile().phases()) row(ph.name, ph.seconds);
    row("other", seconds - phased);
    row("total", seconds);
  }
}

// Runs the scene's remaining steps from the simulation's state, writing what the options ask for. fresh: a
// run from its initial state, which writes step 0's diagnostics row and frame; a resumed run writes rows
// from its next step on, as the run it continues would have. Evaluates nothing the uninterrupted run would
// not, so its steps are the same bits. Returns the exit code: 0, or 128 + the signal that stopped it.
int advance(const Scene& scene, Simulation& sim, const RunOptions& o, bool fresh) {
  const long first = sim.steps_done();
  Progress progress(scene.steps, first);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // A distributed run's files are rank 0's, written from every rank's particles gathered there, as one
  // process holds them, so they are the same bytes.
  const bool root = rank() == 0;
  auto measured = [&] {
    const std::optional<ParticleSet> all = sim.gathered();
    return all ? measure(*all, sim.model().particle_mass()) : Diagnostics{};
  };
  std::optional<DiagnosticsWriter> diagnostics;
  std::optional<VtkWriter> vtk;
  collectively([&] {
    if ((root || sim.distributed()) && !o.vtk.empty()) vtk.emplace(o.vtk);  // a piece per rank
    if (root && !o.diagnostics.empty()) diagnostics.emplace(o.diagnostics);
  });
  const bool diagnosing = !o.diagnostics.empty();
  auto frame = [&](double time) {
    if (sim.distributed())
      vtk->write_piece(sim.own_particles(), time, rank(), rank_count());
    else
      vtk->write(sim.particles(), time);
  };
  std::optional<ProbeWriter> probes;  // rank 0's; every rank measures (each probe is a collective step)
  const bool probing = !o.probes.empty();
  if (probing) {
    if (scene.probes.empty()) throw InputError(fmt::format("--probes: {} has no [[probe]]", scene.source));
    require_probes(sim, scene.probes);
    collectively([&] {
      if (root) probes.emplace(o.probes, scene.probes);
    });
  }
  auto probe = [&](long step) {
    const auto values = measure_probes(sim, scene.probes);
    if (probes) probes->write(step, sim.time(), values);
  };
  if (fresh) {
    if (diagnosing || vtk) sim.evaluate();  // densities for step 0; the first step reuses this evaluation
    if (diagnosing) {
      const Diagnostics d = measured();
      if (diagnostics) diagnostics->write(0, 0.0, 0.0, d);
    }
    if (vtk) frame(0.0);
    if (probing) probe(0);
  }
  if (!o.dump.empty()) sim.keep_last_good(true);
  const StopOnSignals stop;
  long saved = -1;  // the step of the last checkpoint written
  try {
    if (!stop_signal)
      run_to_end(scene, sim, [&](double dt) {
        const long s = sim.steps_done();
        if (diagnosing) {
          const Diagnostics d = measured();
          if (diagnostics) diagnostics->write(s, sim.time(), dt, d);
        }
        if (vtk && s % o.every == 0) frame(sim.time());
        if (probing && s % o.probe_every == 0) probe(s);
        if (!o.checkpoint.empty() && o.checkpoint_every > 0 && s % o.checkpoint_every == 0)
          write_checkpoint(o.checkpoint, scene, sim), saved = s;
        progress.update(s, elapsed());
        // SIGINT or SIGTERM: stop after this whole step (every rank, where one got it)
        return !(sim.distributed() ? any_rank(stop_signal != 0) : stop_signal != 0);
      });
  } catch (const NumericalError&) {
    // The failed state is never written: --dump gets the last good one, as it was before the step.
    if (!o.dump.empty() && sim.last_good())
      if (const std::optional<ParticleSet> all = sim.gathered_last_good()) write_state_csv(o.dump, *all);
    throw;
  }
  // The checkpoint before the dump's evaluation, which the run it continues would not have made.
  if (!o.checkpoint.empty() && saved != sim.steps_done()) write_checkpoint(o.checkpoint, scene, sim);
  summarise(sim, sim.steps_done() - first, elapsed(), o.timing);
  if (!o.dump.empty()) {
    sim.evaluate();  // a, density and pressure at the final state
    if (const std::optional<ParticleSet> all = sim.gathered()) write_state_csv(o.dump, *all);
  }
  if (const int signal = stop_signal) {
    fmt::print(stderr, "forcelab: stopped by {} after step {} (t = {:.9g} s){}\n",
               signal == SIGINT ? "SIGINT" : "SIGTERM", sim.steps_done(), sim.time(),
               o.checkpoint.empty() ? "" : "; checkpoint " + o.checkpoint);
    return 128 + signal;
  }
  return 0;
}

int run(const RunOptions& o, const Registry& registry) {
  Overrides overrides(o.sets);
  if (!o.model.empty()) overrides.set("simulation.model", o.model);
  if (!o.integrator.empty()) overrides.set("simulation.integrator", o.integrator);
  if (!o.steps.empty()) overrides.line("simulation.steps", o.steps);  // as typed: the parser checks it
  if (!o.dt.empty()) overrides.line("simulation.dt", o.dt);
  const Scene scene = load_scene(o.scene, overrides.lines(), registry);
  if (!o.init.empty() && !o.checkpoint.empty())
    throw InputError("--checkpoint: not with --init (a checkpoint reads its scene's blocks again)");
  Progress(scene.steps).setup(o.init.empty() ? scene_particles(scene) : 0);
  ParticleSet particles = o.init.empty() ? make_particles(scene) : read_particles_csv(o.init);
  if (o.threads > 0) omp_set_num_threads(o.threads);
  Simulation sim = make_simulation(scene, registry, std::move(particles));
  sim.distribute();  // under mpirun with several ranks
  return advance(scene, sim, o, true);
}

// Continues a checkpoint: --steps N more steps, or the rest of its scene's.
int resume(const RunOptions& o, const Registry& registry) {
  Resumed r = read_checkpoint(o.from, registry, o.allow_different_build);
  if (!o.steps.empty()) {
    char* end = nullptr;
    const long more = std::strtol(o.steps.c_str(), &end, 10);
    if (*end || more < 0)
      throw InputError(fmt::format("resume --steps {}: expected a whole number of steps >= 0", o.steps));
    r.scene.steps = r.sim.steps_done() + more;
    r.scene.end_time.reset();
  }
  if (o.threads > 0) omp_set_num_threads(o.threads);
  r.sim.distribute();  // under mpirun with several ranks: on any rank count
  if (rank() == 0)
    fmt::print("resumed at step {} (t = {:.9g} s) of {}\n", r.sim.steps_done(), r.sim.time(), r.scene.source);
  return advance(r.scene, r.sim, o, false);
}

struct SweepOptions {
  std::vector<std::string> cases, models, sets;
  bool full = false, own = false;
  std::string out = "sweep.csv", scenes = "scenes/validation", curves;
  int threads = 0;
};

// Runs the work-precision sweep, a progress line per run on stderr, a CSV row per run as it finishes.
int sweep(const SweepOptions& o, const Registry& registry) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  const SweepSelection selection{o.cases, o.models, o.sets, o.scenes, o.full, o.own};
  const std::vector<SweepRun> runs = select_sweep(registry, selection);
  for (const auto& name : models_without_cases(registry))
    if (rank() == 0 &&
        (o.models.empty() || std::find(o.models.begin(), o.models.end(), name) != o.models.end()))
      fmt::print(
          "model {}: no validation case (its speed: forcelab_bench; its stability: forcelab stability)\n",
          name);
  // Rank 0 writes; each run goes to whichever rank is free (farm_sweep).
  std::optional<SweepWriter> writer;
  collectively([&] {
    if (rank() == 0) writer.emplace(o.out, o.curves);
  });
  const auto start = std::chrono::steady_clock::now();
  farm_sweep(runs, selection, registry, [&](std::size_t k, const SweepRows& rows) {
    writer->append(rows);
    fmt::print(stderr, "[{}/{}] {}\n", k + 1, runs.size(), rows.summary);
  });
  if (rank() == 0)
    fmt::print("{} runs in {:.1f} s{}: {}\n", runs.size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
               rank_count() > 1 ? fmt::format(" on {} ranks", rank_count()) : "", o.out);
  return 0;
}

struct StabilityOptions {
  std::vector<std::string> models, integrators;
  std::vector<double> stiffnesses;
  bool own = false;
  std::string out = ".";
  StabilitySetup setup;  // --scenes, --scene, --set, --duration-factor
  int threads = 0;
};

// Maps every model x integrator pair over dt (log spaced around the prediction) and stiffness, finds each
// critical dt (validation/stability.h), and writes both as CSV.
int stability(const StabilityOptions& o, const Registry& registry) {
  // An empty filter lets everything through.
  auto wanted = [](const auto& filter, const auto& value) {
    return filter.empty() || std::find(filter.begin(), filter.end(), value) != filter.end();
  };
  if (o.threads > 0) omp_set_num_threads(o.threads);
  for (const auto& name : o.models)
    if (!registry.find_model(name)) throw InputError(fmt::format("--model {}: no such model", name));
  std::vector<std::string> integrators;
  for (const auto& integrator : registry.integrators())
    if (wanted(o.integrators, integrator.name)) integrators.push_back(integrator.name);
  // The studies, one per model and stiffness, each on whichever rank is free (farm_tasks); rank 0 writes.
  std::vector<std::pair<std::string, double>> studies;
  for (const auto& entry : registry.models()) {
    if (!wanted(o.models, entry.name)) continue;
    // --own: the model's stiffness at its default only.
    std::vector<double> stiffnesses = stability_stiffnesses(entry.name, registry);
    if (o.own) {
      const auto defaults = defaults_of(entry.parameters);
      stiffnesses = {entry.testing.stiffness.empty() ? 0.0 : param(defaults, entry.testing.stiffness)};
    }
    for (double k : stiffnesses)
      if (wanted(o.stiffnesses, k)) studies.emplace_back(entry.name, k);
  }
  OutputFile map_file(nullptr, &std::fclose), critical_file(nullptr, &std::fclose);
  collectively([&] {
    if (rank() != 0) return;
    create_output_folder(o.out);
    map_file = open_output(o.out + "/stability_map.csv");
    critical_file = open_output(o.out + "/stability_critical.csv");
  });
  if (rank() == 0) {
    fmt::print(map_file.get(), "model,integrator,stiffness,dt,outcome,energy_ratio,late_growth\n");
    fmt::print(critical_file.get(),
               "model,integrator,stiffness,measured_dt,predicted_dt,measured_over_predicted,"
               "lowest_dt_tried,theory,estimate_dt,measured_over_estimate,duration\n");
    fmt::print("{:<12} {:<17} {:>9} {:>12} {:>12} {:>9} {:>12} {:>9}  theory\n", "model", "integrator",
               "stiffness", "measured s", "predicted s", "ratio", "estimate s", "ratio");
  }
  // A study's lines: the map's rows, the critical rows, the table's rows.
  auto lines = [&](std::size_t s) {
    const StabilityStudy study =
        stability_study(studies[s].first, studies[s].second, integrators, o.setup, registry);
    std::string map, critical, table;
    for (const auto& p : study.map)
      map += fmt::format("{},{},{:g},{:.6g},{},{:.6g},{:.6g}\n", p.model, p.integrator, p.stiffness, p.dt,
                         outcome_name(p.outcome), p.energy_ratio, p.late_growth);
    for (const auto& c : study.critical) {
      const double ratio = c.measured / c.predicted;
      critical += fmt::format("{},{},{:g},{:.6g},{:.6g},{:.4g},{:.6g},{},{:.6g},{:.4g},{:.6g}\n", c.model,
                              c.integrator, c.stiffness, c.measured, c.predicted, ratio, c.lowest, c.theory,
                              c.estimate, c.measured / c.estimate, c.duration);
      table += fmt::format("{:<12} {:<17} {:>9g} {:>12.4g} {:>12.4g} {:>9.3f} {:>12.4g} {:>9.3f}  {}\n",
                           c.model, c.integrator, c.stiffness, c.measured, c.predicted, ratio, c.estimate,
                           c.measured / c.estimate, c.theory);
    }
    return pack_strings({map, critical, table});
  };
  farm_tasks(studies.size(), lines, [&](std::size_t, const std::string& result) {
    const auto parts = unpack_strings(result);
    fmt::print(map_file.get(), "{}", parts.at(0));
    fmt::print(critical_file.get(), "{}", parts.at(1));
    fmt::print("{}", parts.at(2));
    std::fflush(map_file.get()), std::fflush(critical_file.get()), std::fflush(stdout);
  });
  return 0;
}

}  // namespace

int cli_main(int argc, char** argv, Registry registry) {
  // Under mpirun, MPI for the command's length; every rank parses the same arguments and reads the same
  // files, so each meets the same bad input: rank 0 alone says so.
  const RankSession ranks(argc, argv);
  const bool speaks = rank() == 0;
  if (!built_with_mpi() && launched_ranks() > 1) {
    if (launched_rank() == 0)
      fmt::print(stderr,
                 "forcelab: {} ranks: this build has no MPI (scripts/install-deps installs Open MPI, "
                 "and the build finds it)\n",
                 launched_ranks());
    return 2;
  }
  CLI::App app{"forcelab: compare particle force models on one particle system, grid and integrator set"};
  app.require_subcommand(0, 1);
  std::string simd;
  std::vector<std::string> plugins;
  bool show_version = false;
  app.add_option("--simd", simd,
                 fmt::format("SIMD target of the pair loops (default: the best this CPU runs; available: {})",
                             fmt::join(available_simd_targets(), ", ")));
  app.add_option("--plugin", plugins,
                 "load models (and integrators) from this shared library (repeatable; also FORCELAB_PLUGINS, "
                 "paths separated by ':')");
  app.add_flag("--version", show_version, "print the version, the compiled SIMD targets and the chosen one");
  CLI::App* list_cmd = app.add_subcommand("list", "print every model and integrator with its parameters");
  CLI::App* check_cmd = app.add_subcommand(
      "check", "run the conformance suite on a model: one line per check, exit 1 if one fails");
  std::string check_model;
  check_cmd->add_option("model", check_model, "the model to check")->required();
  CLI::App* run_cmd = app.add_subcommand("run", "run a scene");
  RunOptions o;
  run_cmd->add_option("scene", o.scene, "scene file (TOML)")->required();
  run_cmd->add_option("--model", o.model, "force model (overrides simulation.model)");
  run_cmd->add_option("--integrator", o.integrator, "integrator (overrides simulation.integrator)");
  run_cmd->add_option("--steps", o.steps, "number of steps (overrides simulation.steps)");
  run_cmd->add_option("--dt", o.dt, "time step in s (overrides simulation.dt)");
  run_cmd->add_option("--set", o.sets, "override a scene key: KEY=VALUE, VALUE in TOML (repeatable)");
  run_cmd->add_option("--init", o.init,
                      "initial particles from CSV (x,y,z[,vx,vy,vz]) instead of the blocks");
  CLI::App* resume_cmd = app.add_subcommand(
      "resume", "continue a run from its checkpoint, to the same bits as if it had not stopped");
  resume_cmd->add_option("checkpoint", o.from, "the checkpoint file (forcelab run --checkpoint)")->required();
  resume_cmd->add_option("--steps", o.steps, "run this many more steps (default: the rest of the scene's)");
  resume_cmd->add_flag(
      "--allow-different-build", o.allow_different_build,
      "resume a checkpoint another build wrote (its steps may then differ in the last bits)");
  // What run and resume write; a resumed run writes its rows and frames from its next step on.
  for (CLI::App* cmd : {run_cmd, resume_cmd}) {
    cmd->add_option("--threads", o.threads, "OpenMP threads (default: all cores)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--diagnostics", o.diagnostics, "write one CSV row of observables per step");
    cmd->add_option("--dump", o.dump, "write the final state as CSV, one row per particle in id order");
    cmd->add_option("--timing", o.timing, "write the phase timings as CSV");
    cmd->add_option(
        "--vtk", o.vtk,
        "write VTK frames (DIR/frame_NNNNN.vtp; on K ranks frame_NNNNN.pvtp and a piece a rank) and "
        "their index DIR/run.pvd");
    cmd->add_option("--every", o.every,
                    "with --vtk: a frame every K steps (default 1; and a fresh run's step 0)")
        ->check(CLI::PositiveNumber);
    cmd->add_option(
        "--probes", o.probes,
        "write the scene's [[probe]] values as CSV, a row at step 0 and every --probe-every steps");
    cmd->add_option("--probe-every", o.probe_every, "with --probes: a row every K steps (default 1)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--checkpoint", o.checkpoint,
                    "write the run's state to this file at its end, on SIGINT or SIGTERM, and every "
                    "--checkpoint-every steps (to continue with forcelab resume)");
    cmd->add_option("--checkpoint-every", o.checkpoint_every, "with --checkpoint: also every K steps")
        ->check(CLI::PositiveNumber);
  }

  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep", "run the validation cases over dt, resolution, stiffness, ...: one CSV row per run");
  SweepOptions so;
  sweep_cmd->add_option("--case", so.cases, "only this validation case (repeatable)");
  sweep_cmd->add_option("--model", so.models, "only runs of this model (repeatable)");
  sweep_cmd->add_flag("--full", so.full, "the larger sweep (finer resolutions, more integrators)");
  sweep_cmd->add_flag("--own", so.own,
                      "only each case's own setting (its scene unchanged but for the model)");
  sweep_cmd->add_option("--set", so.sets,
                        "override a key of every scene: KEY=VALUE, VALUE in TOML (repeatable)");
  sweep_cmd->add_option("--out", so.out, "CSV to write (default sweep.csv)");
  sweep_cmd->add_option("--curves", so.curves,
                        "also write each run's measured curve (the dam-break front Z(T)) to this CSV");
  sweep_cmd->add_option("--scenes", so.scenes, "folder of the validation scenes (default scenes/validation)");
  sweep_cmd->add_option("--threads", so.threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);

  CLI::App* stability_cmd =
      app.add_subcommand("stability", "measure each model x integrator's critical dt against theory");
  StabilityOptions sto;
  stability_cmd->add_option("--model", sto.models, "only this model (repeatable)");
  stability_cmd->add_option("--integrator", sto.integrators, "only this integrator (repeatable)");
  stability_cmd->add_option(
      "--stiffness", sto.stiffnesses,
      "only this stiffness of the map (repeatable; each model's values: forcelab list)");
  stability_cmd->add_flag("--own", sto.own, "only each model's own stiffness (its parameter's default)");
  stability_cmd->add_option("--out", sto.out, "folder for stability_map.csv and stability_critical.csv");
  stability_cmd->add_option("--scenes", sto.setup.scenes_dir,
                            "folder of the validation scenes (default scenes/validation)");
  stability_cmd->add_option("--scene", sto.setup.scene,
                            "run this scene file instead of each model's stability scene (at its own state: "
                            "runs of 400 estimated steps, classified by blowup and the escape bound)");
  stability_cmd->add_option("--set", sto.setup.overrides, "KEY=VALUE override of --scene (repeatable)");
  stability_cmd
      ->add_option("--duration-factor", sto.setup.duration_factor,
                   "each run's simulated time as a fraction of the model's (default 1)")
      ->check(CLI::PositiveNumber);
  stability_cmd->add_option("--threads", sto.threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);

  const std::string first = argc > 1 ? argv[1] : "";
  const std::vector<std::string> commands = {"list", "check", "run", "resume", "sweep", "stability"};
  if (!first.empty() && first[0] != '-' &&
      std::find(commands.begin(), commands.end(), first) == commands.end()) {
    if (speaks)
      fmt::print(stderr, "forcelab: unknown command '{}' (did you mean '{}'?)\n", one_line(first),
                 nearest_name(first, commands));
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (speaks) fmt::print(stderr, "forcelab: {}\n", one_line(e.what()));
    return 2;
  }
  try {
    choose_simd_target(simd);
    load_plugins(plugins, registry);
    if (show_version) {
      fmt::print(
          "forcelab {}\nsimd targets compiled: {}\nsimd targets this CPU runs: {}\nsimd target chosen: {}\n"
          "mpi: {}\n",
          version(), fmt::join(compiled_simd_targets(), ", "), fmt::join(available_simd_targets(), ", "),
          chosen_simd_target(), built_with_mpi() ? "yes" : "no");
      return 0;
    }
    if (app.get_subcommands().empty()) {
      fmt::print(stderr, "{}", app.help());
      return 2;
    }
    // run splits its particles over the ranks, sweep and stability their runs; the rest would repeat the
    // same work on each.
    if (rank_count() > 1 && !*run_cmd && !*resume_cmd && !*sweep_cmd && !*stability_cmd)
      throw InputError(
          fmt::format("{} on {} ranks: only run, resume, sweep and stability run under mpirun; run it "
                      "as one process",
                      app.get_subcommands()[0]->get_name(), rank_count()));
    if (*list_cmd) list(registry);
    if (*check_cmd) return check_model_conforms(check_model, registry) ? 0 : 1;
    if (*run_cmd) return run(o, registry);
    if (*resume_cmd) return resume(o, registry);
    if (*sweep_cmd) return sweep(so, registry);
    if (*stability_cmd) return stability(sto, registry);
    return 0;
  } catch (const InputError& e) {
    if (speaks) fmt::print(stderr, "forcelab: {}\n", e.what());
    return 2;
  } catch (const NumericalError& e) {
    if (speaks) fmt::print(stderr, "forcelab: {}\n", e.what());
    return 3;
  } catch (const RanksStopped&) {
    return 2;  // the rank that failed has said why
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "forcelab: rank {}: out of memory\n", rank());
    return 2;
  }
}

}  // namespace forcelab
