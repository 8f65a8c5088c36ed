#include "validation/conformance.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "core/columns.h"
#include "core/diagnostics.h"
#include "core/error.h"
#include "core/overrides.h"
#include "core/scene.h"
#include "core/thread_count.h"
#include "engine/simd.h"
#include "engine/simulation.h"

namespace forcelab {

namespace {

using Status = CheckResult::Status;

// The model's test scene, its blocks jittered by 5% of their spacing.
Scene test_scene(const ModelEntry& entry, const Registry& registry) {
  if (entry.testing.scene.empty())
    throw InputError(
        fmt::format("check {}: the model declares no test scene (ModelTesting::scene)", entry.name));
  Overrides o;
  o.set("simulation.model", entry.name);
  const Scene plain = parse_scene(entry.testing.scene, entry.name + " test scene", o.lines(), registry);
  for (std::size_t b = 0; b < plain.blocks.size(); ++b) o.set(fmt::format("block.{}.jitter", b), 0.05);
  return parse_scene(entry.testing.scene, entry.name + " test scene", o.lines(), registry);
}

// What every check starts from: the test state, the model's stable step there and the box.
struct Fixture {
  const ModelEntry& entry;
  const Registry& registry;
  Scene scene;
  ParticleSet state;
  External box;  // the scene's domain, without gravity or walls
  double dt;     // the model's stable step for the test state

  std::unique_ptr<ForceModel> model() const { return entry.make(scene.model_parameters); }
  Simulation simulation(ParticleSet p, const std::string& integrator = "leapfrog",
                        std::optional<float> skin = std::nullopt) const {
    const IntegratorEntry* i = registry.find_integrator(integrator);
    return Simulation(std::move(p), model(), i->make(defaults_of(i->parameters)), box, skin);
  }
  Simulation simulation() const { return simulation(state); }
};

Fixture make_fixture(const ModelEntry& entry, const Registry& registry) {
  Scene scene = test_scene(entry, registry);
  ParticleSet p = make_particles(scene);
  External box;
  for (int k = 0; k < 3; ++k)
    box.box_min[k] = float(scene.domain_min[k]), box.box_max[k] = float(scene.domain_max[k]);
  box.periodic = scene.periodic;
  Fixture f{entry, registry, std::move(scene), std::move(p), box, 0.0};
  f.dt = f.simulation().stable_dt();
  // Random velocities: each particle moves up to 2% of a spacing in a stable step.
  const double v = 0.02 * f.scene.blocks.front().spacing / f.dt;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-float(v), float(v));
  for (std::size_t i = 0; i < f.state.size(); ++i)
    f.state.vx[i] = u(rng), f.state.vy[i] = u(rng), f.state.vz[i] = u(rng);
  f.dt = f.simulation().stable_dt();
  return f;
}

std::vector<float> by_id(const ParticleSet& p, const Column& column) {
  std::vector<float> out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[p.id[i]] = column[i];
  return out;
}

// The same state to the bit: the core columns, and the integrated state with its rates.
bool same_bits(const ParticleSet& a, const ParticleSet& b) {
  if (a.id != b.id || a.integrated().size() != b.integrated().size()) return false;
  const std::size_t bytes = a.size() * sizeof(float);
  for (auto col : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
                   &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    if (std::memcmp((a.*col).data(), (b.*col).data(), bytes) != 0) return false;
  for (std::size_t q = 0; q < a.integrated().size(); ++q) {
    const auto &qa = a.integrated()[q], &qb = b.integrated()[q];
    if (std::memcmp(a.column(qa.value).data(), b.column(qb.value).data(), bytes) != 0 ||
        std::memcmp(a.column(qa.rate).data(), b.column(qb.rate).data(), bytes) != 0)
      return false;
  }
  return true;
}

// The state after 5 steps of a tenth of the stable step, evaluated.
ParticleSet five_steps(const Fixture& f, ParticleSet p, const std::string& integrator = "leapfrog") {
  Simulation sim = f.simulation(std::move(p), integrator);
  for (int s = 0; s < 5; ++s) sim.step(0.1 * f.dt);
  sim.evaluate();
  return sim.particles();
}

CheckResult result(const char* name, bool ok, std::string detail) {
  return {name, ok ? Status::passed : Status::failed, std::move(detail)};
}

double magnitude(const ParticleSet& p, std::size_t i) {
  return std::sqrt(double(p.ax[i]) * p.ax[i] + double(p.ay[i]) * p.ay[i] + double(p.az[i]) * p.az[i]);
}

CheckResult forces_sum_to_zero(const Fixture& f) {
  Simulation sim = f.simulation();
  sim.evaluate();
  const auto& p = sim.particles();
  double sum[3] = {0, 0, 0}, total = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    sum[0] += p.ax[i], sum[1] += p.ay[i], sum[2] += p.az[i];
    total += magnitude(p, i);
  }
  if (!(total > 0.0))
    return result("forces sum to zero", false, "no particle of the test state feels a force");
  // Each pair's terms are added to both particles, exactly negated: only the float rounding of each
  // particle's sum is left, at most (terms per particle) x 6e-8 of their magnitudes; 1e-6 allows ~16
  // terms a particle at full cancellation. Measured: ~5e-9 for the shipped models.
  const double worst = std::max({std::abs(sum[0]), std::abs(sum[1]), std::abs(sum[2])}) / total;
  return result("forces sum to zero", worst < 1e-6,
                fmt::format("|sum of M a| = {:.2g} of sum |M a| (bound 1e-6)", worst));
}

// The totals the model says it conserves (ForceModel::conserved): their rates sum to zero but for
// rounding.
CheckResult conserved_totals(const Fixture& f) {
  const std::vector<std::string> names = f.model()->conserved();
  if (names.empty()) return {"conserved totals", Status::skipped, "the model declares no conserved total"};
  Simulation sim = f.simulation();
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  double worst = 0.0;
  std::string detail;
  for (const std::string& name : names) {
    const std::size_t h = p.find_column(name);
    const auto q = std::find_if(p.integrated().begin(), p.integrated().end(),
                                [&](const ParticleSet::Integrated& c) { return c.value == h; });
    if (h == ParticleSet::npos || q == p.integrated().end())
      return result("conserved totals", false, fmt::format("'{}' is not an integrated column", name));
    double sum = 0.0, total = 0.0;
    for (float r : p.column(q->rate)) sum += r, total += std::abs(r);
    if (!(total > 0.0))
      return result("conserved totals", false, fmt::format("'{}' does not change in the test state", name));
    worst = std::max(worst, std::abs(sum) / total);
    detail += fmt::format("{}{}: |sum of rates| = {:.2g} of their sum |rates|", detail.empty() ? "" : "; ",
                          name, std::abs(sum) / total);
  }
  // As for the forces: each pair's terms are added to both particles, exactly negated, and only each
  // particle's rounding is left. Measured: 4.4e-9 for the test model of tests/test_models.cpp.
  return result("conserved totals", worst < 1e-6, detail + " (bound 1e-6)");
}

CheckResult permutation(const Fixture& f) {
  ParticleSet shuffled = f.state;
  std::vector<std::uint32_t> order(shuffled.size());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(12));
  shuffled.reorder(order);  // ids travel with their particles
  const ParticleSet a = five_steps(f, f.state), b = five_steps(f, std::move(shuffled));
  // The grid orders particles by (cell, id) whatever order they came in: every sum is taken in the same
  // order, so the results are equal, not merely close.
  bool ok = true;
  for (auto col : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
                   &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    ok = ok && by_id(a, a.*col) == by_id(b, b.*col);
  return result("permutation", ok,
                "5 steps from the test state and from it shuffled in memory, compared by id");
}

CheckResult threads(const Fixture& f) {
  // Three threads split the pair loops' layers unevenly (LayerSchedule).
  const ThreadCount restore;  // the count of before, back when this returns
  std::vector<std::string> differ;
  for (const auto& integrator : f.registry.integrators()) {
    omp_set_num_threads(1);
    const ParticleSet one = five_steps(f, f.state, integrator.name);
    for (int t : {2, 3}) {
      omp_set_num_threads(t);
      if (const int got = team_size(); got != t) {  // OMP_THREAD_LIMIT: a comparison of 1 thread with 1
        return result("threads", false,
                      fmt::format("asked for {} threads, got {}: nothing compared", t, got));
      }
      if (!same_bits(one, five_steps(f, f.state, integrator.name)))
        differ.push_back(fmt::format("{} on {} threads", integrator.name, t));
    }
  }
  return result("threads", differ.empty(),
                differ.empty() ? "every integrator, 5 steps: the same bits on 1, 2 and 3 threads"
                               : "differs from 1 thread: " + differ.front());
}

CheckResult simd_targets(const Fixture& f) {
  const std::string before = chosen_simd_target();
  const auto targets = available_simd_targets();
  std::vector<ParticleSet> results;
  std::string differ;
  for (const auto& t : targets) {
    choose_simd_target(t);
    results.push_back(five_steps(f, f.state));
    if (!same_bits(results.front(), results.back()) && differ.empty()) differ = t;
  }
  choose_simd_target(before);
  return result("simd targets", differ.empty(),
                differ.empty()
                    ? fmt::format("5 steps: the same bits on {}", fmt::format("{}", fmt::join(targets, ", ")))
                    : fmt::format("{} differs from {}", differ, targets.front()));
}

CheckResult reused_grid(const Fixture& f) {
  Simulation fresh = f.simulation(f.state, "leapfrog", 0.0f),
             reused = f.simulation(f.state, "leapfrog", 0.5f);
  // Steps so short that no particle leaves the skin: the second grid is built once and reused.
  for (int s = 0; s < 4; ++s) fresh.step(1e-3 * f.dt), reused.step(1e-3 * f.dt);
  fresh.evaluate(), reused.evaluate();
  const auto& pf = fresh.particles();
  const auto& pr = reused.particles();
  double scale = 0.0, diff = 0.0;
  for (auto col : {&ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az}) {
    const auto a = by_id(pf, pf.*col), b = by_id(pr, pr.*col);
    for (std::size_t i = 0; i < a.size(); ++i)
      scale = std::max(scale, double(std::abs(a[i]))), diff = std::max(diff, double(std::abs(a[i] - b[i])));
  }
  // The same pairs summed in another order (the cells differ): float rounding only, a few 1e-7 of the
  // largest term; 1e-5 of the largest acceleration leaves room for sums of cancelling terms.
  const bool once = reused.grid().builds() == 1;
  return result(
      "reused grid", once && diff <= 1e-5 * scale,
      fmt::format("skin 0.5 (built {} time{}) against skin 0: max |a difference| = {:.2g} of max |a| "
                  "(bound 1e-5)",
                  reused.grid().builds(), reused.grid().builds() == 1 ? "" : "s", diff / scale));
}

CheckResult finish_once(const Fixture& f) {
  // Finishing a particle poisons its velocity, as an integrator's update there would change it: a pass that
  // read the velocity of a finished particle would give another acceleration. Three evaluations on the same
  // cells take a model with a pair list through its sources (the grid's ranges, listing, the list).
  const ThreadCount restore;  // the count of before, back when this returns
  std::string problem;
  for (int t : {1, 2, 3}) {
    omp_set_num_threads(t);
    auto model = f.model(), plain = f.model();
    ParticleSet p = f.state;
    model->attach(p), plain->attach(p);
    UniformGrid grid(f.box.box_min, f.box.box_max, model->interaction_radius(), 0.0f, model->grid_split_x(),
                     f.box.periodic);
    if (model->interaction_radius() > 0.0f) grid.build(p);
    Profile profile;
    for (int evaluation = 0; evaluation < 3 && problem.empty(); ++evaluation) {
      ParticleSet expected = p;
      plain->compute(expected, grid, profile, finish_nothing);
      ParticleSet q = p;
      std::vector<std::atomic<int>> calls(q.size());
      std::vector<float> seen(q.size());
      model->compute(q, grid, profile, [&](std::uint32_t begin, std::uint32_t end) {
        for (std::uint32_t i = begin; i < end; ++i) {
          ++calls[i];
          seen[i] = q.ax[i];
          q.vx[i] = q.vy[i] = q.vz[i] = std::numeric_limits<float>::quiet_NaN();
        }
      });
      for (std::size_t i = 0; i < q.size() && problem.empty(); ++i) {
        if (calls[i] != 1)
          problem = fmt::format("particle {} finished {} times ({} threads)", q.id[i], calls[i].load(), t);
        else if (std::memcmp(&seen[i], &q.ax[i], sizeof(float)) != 0)
          problem =
              fmt::format("particle {} finished before its acceleration was final ({} threads)", q.id[i], t);
        else if (!(q.ax[i] == expected.ax[i] && q.ay[i] == expected.ay[i] && q.az[i] == expected.az[i]))
          problem =
              fmt::format("particle {}'s acceleration read a finished velocity ({} threads)", q.id[i], t);
      }
    }
  }
  return result("finish once", problem.empty(),
                problem.empty() ? "once per particle, after its last term, on 1, 2 and 3 threads" : problem);
}

CheckResult guard_scan(const Fixture& f) {
  // leapfrog's guard scans each particle as the evaluation finishes it, the others after the step: either
  // way its extremes must be those of a fresh scan of the state the step left (exact maxima: equal).
  const ThreadCount restore;  // the count of before, back when this returns
  std::string problem;
  for (const auto& integrator : f.registry.integrators())
    for (int t : {1, 2, 3}) {
      omp_set_num_threads(t);
      Simulation sim = f.simulation(f.state, integrator.name);
      for (int s = 0; s < 3 && problem.empty(); ++s) {
        sim.step(0.1 * f.dt);
        const StateScan fresh = scan_state(sim.particles(), sim.model().stable_dt_needs_acceleration());
        if (!(sim.last_bounds().max_speed == fresh.bounds.max_speed &&
              sim.last_bounds().max_acceleration == fresh.bounds.max_acceleration))
          problem = fmt::format(
              "{} on {} threads, step {}: the guard saw |v| {:.9g}, |a| {:.9g}; the state has "
              "{:.9g}, {:.9g}",
              integrator.name, t, s + 1, sim.last_bounds().max_speed, sim.last_bounds().max_acceleration,
              fresh.bounds.max_speed, fresh.bounds.max_acceleration);
      }
    }
  return result("guard scan", problem.empty(),
                problem.empty() ? "every integrator on 1, 2 and 3 threads, 3 steps: the new state's extremes"
                                : problem);
}

CheckResult reference(const Fixture& f) {
  Simulation sim = f.simulation();
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  const auto a = sim.model().reference_accelerations(p, sim.grid());
  if (a.empty()) return {"reference", Status::skipped, "the model offers no reference evaluation"};
  if (a.size() != p.size()) return result("reference", false, "the reference has another particle count");
  double scale = 0.0, diff = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double got[3] = {p.ax[i], p.ay[i], p.az[i]};
    for (int k = 0; k < 3; ++k)
      scale = std::max(scale, std::abs(a[i][k])), diff = std::max(diff, std::abs(got[k] - a[i][k]));
  }
  // Float arithmetic against double: a few float roundings per term and per sum, amplified where the terms
  // cancel (sph's pressure is k (rho - rho_rest), rho within a few % of rho_rest: ~30x). Measured: ~1e-6 of
  // the largest acceleration for the shipped models; 1e-4 is met by any float evaluation of the same terms.
  return result("reference", diff <= 1e-4 * scale,
                fmt::format("max |a - a_double| = {:.2g} of max |a| (bound 1e-4), over every pair in double",
                            diff / scale));
}

CheckResult energy_gradient(const Fixture& f) {
  auto model = f.model();
  ParticleSet p = f.state;
  model->attach(p);
  std::fill(p.vx.begin(), p.vx.end(), 0.0f), std::fill(p.vy.begin(), p.vy.end(), 0.0f),
      std::fill(p.vz.begin(), p.vz.end(), 0.0f);  // at rest: only conservative forces act
  const float radius = model->interaction_radius();
  // A skin, so that the cells still hold every pair when a particle is moved by the differences' step.
  UniformGrid grid(f.box.box_min, f.box.box_max, radius, 0.1f * radius, model->grid_split_x(),
                   f.box.periodic);
  if (radius > 0.0f) grid.build(p);
  if (!model->potential_energy(p, grid))
    return {"energy gradient", Status::skipped, "the model has no potential energy"};
  Profile profile;
  model->compute(p, grid, profile, finish_nothing);
  const double mass = model->particle_mass(), h = 1e-4 * f.scene.blocks.front().spacing;
  double worst = 0.0, scale = 0.0;
  Column* axes[3] = {&p.x, &p.y, &p.z};
  const Column* acc[3] = {&p.ax, &p.ay, &p.az};
  // Central differences of U at ten particles spread over the set: -(U(x + h) - U(x - h)) / (2 h).
  for (std::size_t s = 0; s < 10; ++s) {
    const std::size_t i = s * p.size() / 10;
    for (int k = 0; k < 3; ++k) {
      float& x = (*axes[k])[i];
      const float x0 = x, up = float(x0 + h), down = float(x0 - h);
      x = up;
      const double u_up = *model->potential_energy(p, grid);
      x = down;
      const double u_down = *model->potential_energy(p, grid);
      x = x0;
      const double fd = -(u_up - u_down) / (double(up) - double(down)), force = mass * (*acc[k])[i];
      worst = std::max(worst, std::abs(fd - force)), scale = std::max(scale, std::abs(force));
    }
  }
  if (!(scale > 0.0)) return result("energy gradient", false, "no force at the particles sampled");
  // The differences' truncation, U''' h^2 / 6, is ~1e-6 of the force at h = 1e-3 spacings; the float
  // accelerations carry ~1e-6 too. A wrong sign or factor in any term is an error of order 1.
  return result(
      "energy gradient", worst <= 1e-3 * scale,
      fmt::format("max |F + dU/dx| = {:.2g} of max |F| at 10 particles (bound 1e-3)", worst / scale));
}

// The largest kinetic energy of leapfrog on the test scene as it is (gravity and walls included) for
// `duration` at a fixed dt; throws NumericalError where the run blows up.
// The largest kinetic energy of a leapfrog run at dt for `duration`, or the first that passes stop_above
// (the run stops there: a failing check is decided, and a state blowing apart only gets dearer to step).
double largest_kinetic_energy(const Fixture& f, double duration, double dt,
                              double stop_above = std::numeric_limits<double>::infinity()) {
  Scene scene = f.scene;
  scene.integrator = "leapfrog";
  Simulation sim = make_simulation(scene, f.registry, make_particles(scene));
  sim.set_guard_factor(std::numeric_limits<double>::infinity());
  double largest = 0.0;
  for (long k = 0; k < std::lround(duration / dt) && !(largest > stop_above); ++k) {
    sim.step(dt);
    largest = std::max(largest, measure(sim.particles(), sim.model().particle_mass()).kinetic_energy);
  }
  return largest;
}

CheckResult stable_dt_honest(const Fixture& f) {
  // At a fixed dt of 0.9 times the estimate for the scene's first state, for 200 such steps; against a run
  // at an eighth of that step. A fixed dt, so that no term of the estimate that shrinks as the run heats
  // up (a speed limit) can hide an estimate too long for the model's stiffness.
  Scene scene = f.scene;
  Simulation probe = make_simulation(scene, f.registry, make_particles(scene));
  const double dt0 = probe.stable_dt(), duration = 200.0 * dt0;
  double reference = 0.0;
  try {
    reference = largest_kinetic_energy(f, duration, dt0 / 8.0);
  } catch (const NumericalError& e) {
    return result("stable_dt honest", false,
                  fmt::format("leapfrog at 1/8 of stable_dt blew up: {}", e.what()));
  }
  try {
    // Unstable leapfrog grows exponentially: past kEscapeBound times the reference's energy within the run.
    const double bound = kEscapeBound * std::max(reference, std::numeric_limits<double>::min());
    const double at = largest_kinetic_energy(f, duration, 0.9 * dt0, bound);
    const bool ok = at <= bound;
    return result("stable_dt honest", ok,
                  fmt::format("leapfrog at 0.9 x stable_dt ({:.3g} s) for 200 steps: largest kinetic energy "
                              "{:.3g} of a run at 1/8 of the step (bound {:g})",
                              0.9 * dt0, reference > 0.0 ? at / reference : 0.0, kEscapeBound));
  } catch (const NumericalError& e) {
    return result("stable_dt honest", false,
                  fmt::format("leapfrog at 0.9 x stable_dt blew up: {}", e.what()));
  }
}

}  // namespace

std::vector<CheckResult> run_conformance(const std::string& model, const Registry& registry,
                                         const std::function<void(const CheckResult&)>& report) {
  const ModelEntry* entry = registry.find_model(model);
  if (!entry) {
    std::vector<std::string> names;
    for (const auto& m : registry.models()) names.push_back(m.name);
    throw InputError(
        fmt::format("check {}: no such model (did you mean '{}'?)", model, nearest_name(model, names)));
  }
  const Fixture f = make_fixture(*entry, registry);
  const std::pair<const char*, CheckResult (*)(const Fixture&)> checks[] = {
      {"forces sum to zero", forces_sum_to_zero},
      {"conserved totals", conserved_totals},
      {"permutation", permutation},
      {"threads", threads},
      {"simd targets", simd_targets},
      {"reused grid", reused_grid},
      {"finish once", finish_once},
      {"guard scan", guard_scan},
      {"reference", reference},
      {"energy gradient", energy_gradient},
      {"stable_dt honest", stable_dt_honest}};
  std::vector<CheckResult> results;
  for (const auto& [name, check] : checks) {
    CheckResult r;
    try {
      r = check(f);
    } catch (const NumericalError& e) {
      r = {name, Status::failed, std::string("the run guard stopped a run: ") + e.what()};
    }
    results.push_back(r);
    if (report) report(results.back());
  }
  return results;
}

bool check_model_conforms(const std::string& model, const Registry& registry) {
  int failed = 0, skipped = 0, count = 0;
  run_conformance(model, registry, [&](const CheckResult& r) {
    ++count;
    failed += r.status == Status::failed, skipped += r.status == Status::skipped;
    const char* tag = r.status == Status::passed ? "ok  " : r.status == Status::failed ? "FAIL" : "skip";
    fmt::print("{} {}: {}\n", tag, r.name, r.detail);
    std::fflush(stdout);
  });
  fmt::print("{}: {} of {} checks passed, {} failed, {} skipped\n", model, count - failed - skipped, count,
             failed, skipped);
  return failed == 0;
}

}  // namespace forcelab
