#include "engine/simulation.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/core.h>
#include <omp.h>

#include "core/columns.h"
#include "core/diagnostics.h"
#include "core/error.h"
#include "core/ranks.h"

namespace forcelab {

namespace {
// Sets the acceleration of every particle of [begin, end) that is not fluid to 0, so that no integrator
// moves it (Kind).
void hold_boundary(ParticleSet& p, std::size_t kinds, std::uint32_t begin, std::uint32_t end) {
  const float* kind = p.column(kinds).data();
  for (std::uint32_t i = begin; i < end; ++i)
    if (kind[i] != float(std::uint8_t(Kind::kFluid))) p.ax[i] = p.ay[i] = p.az[i] = 0.0f;
}

// A grid over an empty box (never searched) keeps compute()'s signature uniform for grid-free models.
UniformGrid make_grid(const External& e, const ForceModel& m, float skin) {
  const float radius = m.interaction_radius();
  return radius > 0.0f
             ? UniformGrid(e.box_min, e.box_max, radius, skin * radius, m.grid_split_x(), e.periodic)
             : UniformGrid({0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f}, 1.0f);
}
}  // namespace

Simulation::Simulation(ParticleSet particles, std::unique_ptr<ForceModel> model,
                       std::unique_ptr<Integrator> integrator, const External& external,
                       std::optional<float> skin)
    : particles_(std::move(particles)),
      model_(std::move(model)),
      integrator_(std::move(integrator)),
      external_(external),
      grid_(make_grid(external, *model_, skin.value_or(model_->default_skin()))) {
  if (const std::size_t kinds = particles_.kinds(); kinds != ParticleSet::npos)
    for (float k : particles_.column(kinds))
      if (!model_->supports(Kind(std::uint8_t(k))))
        throw InputError(fmt::format("model {} does not take {} particles ([[box]], [[block]] kind)",
                                     model_->name(), kind_name(Kind(std::uint8_t(k)))));
  model_->attach_walls(external_);  // first: a model may set its new columns from the scene's gravity
  model_->attach(particles_);
  integrator_->attach(particles_);
  particle_count_ = particles_.size();
}

void Simulation::distribute() {
  if (rank_count() < 2 || ranks_) return;
  if (!(model_->interaction_radius() > 0.0f))
    throw InputError(
        fmt::format("model {} on {} ranks: a model without an interaction radius runs as one process",
                    model_->name(), rank_count()));
  ranks_ = std::make_unique<Decomposition>();
  // A loaded state: split without a build, as one process goes on. The window is the grid's new
  // generation, so a model's kept state of the old one (a contact list) is made again, with the same bits.
  if (grid_.builds() > 0) ranks_->adopt(particles_, grid_);
}

std::pair<std::uint32_t, std::uint32_t> Simulation::own() const {
  if (ranks_) return {ranks_->own_begin(), ranks_->own_end()};
  return {0, std::uint32_t(particles_.size())};
}

std::optional<ParticleSet> Simulation::gathered() const {
  if (!ranks_) return particles_;
  return Decomposition::gather(particles_, ranks_->own_begin(), ranks_->own_end());
}

ParticleSet Simulation::own_particles() const {
  ParticleSet own = particles_;
  const auto [begin, end] = this->own();
  std::vector<std::uint32_t> others;
  for (std::uint32_t i = 0; i < own.size(); ++i)
    if (i < begin || i >= end) others.push_back(i);
  own.replace_rows(others, {}, true);
  return own;
}

std::optional<ParticleSet> Simulation::gathered_last_good() const {
  if (!last_good_) return std::nullopt;
  if (!ranks_) return last_good_;
  return Decomposition::gather(*last_good_, last_good_own_.first, last_good_own_.second);
}

ScanPart Simulation::own_scan(const ParticleSet& p) const {
  const auto [begin, end] = own();
  ScanPart whole;
  const bool acceleration = model_->stable_dt_needs_acceleration();
  std::vector<ScanPart> parts(static_cast<std::size_t>(omp_get_max_threads()));
  for_each_chunk(end - begin, [&](std::size_t b, std::size_t m) {
    parts[std::size_t(omp_get_thread_num())].add(scan_part(p, acceleration, begin + b, begin + b + m));
  });
  for (const auto& part : parts) whole.add(part);
  return whole;
}

void Simulation::evaluate_into(ParticleSet& p, const Finish& before, const Finish& then, bool scan) {
  ghosts_current_ = false;
  const bool gridded = model_->interaction_radius() > 0.0f;
  // The integrator's update and the grid's check of the positions it leaves, in one pass over each
  // thread's chunk (untimed: it counts as the integrator's). The grid's own time is then its builds.
  std::atomic<bool> moved{false};
  if (before)
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      before(std::uint32_t(b), std::uint32_t(b + m));
      if (gridded && !ranks_ && grid_.moved_too_far(p, b, b + m))
        moved.store(true, std::memory_order_relaxed);
    });
  if (gridded && ranks_) {
    // Every rank builds where one process would: where one of its own particles has moved too far (the
    // ghosts' positions are their owners' and are checked there).
    ScopedTimer t(profile_, "grid");
    const auto [begin, end] = own();
    std::atomic<bool> own_moved{grid_.builds() == 0};
    for_each_chunk(end - begin, [&](std::size_t b, std::size_t m) {
      if (grid_.moved_too_far(p, begin + b, begin + b + m)) own_moved.store(true, std::memory_order_relaxed);
    });
    if (any_rank(own_moved.load())) {
      ranks_->redistribute(p, grid_);
      grid_.build(p);
      ranks_->index(grid_);
    } else {
      grid_.update(p, false);
    }
  } else if (gridded) {
    ScopedTimer t(profile_, "grid");
    before ? grid_.update(p, moved.load()) : grid_.update(p);
  }
  const auto [own_begin, own_end] = own();
  const bool external = external_.active(), acceleration = model_->stable_dt_needs_acceleration();
  const std::size_t kinds = p.kinds();
  if (scan) scan_parts_.assign(std::size_t(omp_get_max_threads()), {});
  model_->compute(p, grid_, profile_, [&](std::uint32_t begin, std::uint32_t end) {
    if (external) add_external(p, external_, begin, end);
    if (kinds != ParticleSet::npos) hold_boundary(p, kinds, begin, end);
    if (then) then(begin, end);
    if (scan && std::max(begin, own_begin) < std::min(end, own_end))  // the own particles alone
      scan_parts_[std::size_t(omp_get_thread_num())].part.add(
          scan_part(p, acceleration, std::max(begin, own_begin), std::min(end, own_end)));
  });
}

void Simulation::evaluate() {
  evaluate_into(particles_, {}, {}, false);
  acceleration_current_ = true;
}

void Simulation::save(StateWriter& w) const {
  // Rank 0 of a distributed run writes what one process would: every rank's particles and the grid's build
  // rows gathered in the one process's memory order (every rank calls it).
  std::optional<ParticleSet> all;
  std::optional<UniformGrid> grid;
  if (ranks_) {
    all = gathered();
    const std::vector<float> rows = grid_.build_rows(ranks_->own_begin(), ranks_->own_end());
    const std::vector<float> every = concatenated_floats(gather_to_root(bytes_of(rows)));
    if (!all) return;
    grid.emplace(grid_);
    grid->set_build_rows(every);
  }
  w.value(time_), w.value(std::int64_t(steps_)), w.value(std::uint8_t(acceleration_current_));
  w.value(last_bounds_);
  w.value(std::uint8_t(initial_energy_.has_value()));
  w.value(initial_energy_.value_or(Energy{0.0, 0.0, 0.0}));
  (all ? *all : particles_).save(w);
  (grid ? *grid : grid_).save(w);
  model_->save_state(w, grid_);  // on a rank, one a single process loads whole (ForceModel::save_state)
}

void Simulation::load(StateReader& r) {
  time_ = r.value<double>(), steps_ = long(r.value<std::int64_t>());
  acceleration_current_ = r.value<std::uint8_t>() != 0;
  last_bounds_ = r.value<StateBounds>();
  const bool energy = r.value<std::uint8_t>() != 0;
  const Energy e = r.value<Energy>();
  initial_energy_ = energy ? std::optional<Energy>(e) : std::nullopt;
  if (!std::isfinite(time_) || steps_ < 0) r.fail();
  particles_.load(r);
  // The model's and the integrator's columns are the saved ones: attaching finds them by name.
  model_->attach(particles_);
  integrator_->attach(particles_);
  grid_.load(r);
  if (model_->interaction_radius() > 0.0f && grid_.builds() > 0 &&
      grid_.end(std::uint32_t(grid_.cell_count() - 1)) != particles_.size())
    r.fail();
  model_->load_state(r, grid_);
}

void Simulation::keep_last_good(bool keep) {
  if (keep)
    last_good_.emplace(particles_);
  else
    last_good_.reset();
}

void Simulation::prepare() {
  if (!acceleration_current_) evaluate();
  // Before the first step the guard has not scanned yet: its report of the last good state needs this one.
  if (steps_ == 0) {
    if (ranks_) {
      ScanPart part = own_scan(particles_);
      std::array<double, 2> extremes = {part.v2, part.a2};
      max_over_ranks(extremes);
      last_bounds_ = {std::sqrt(extremes[0]), std::sqrt(extremes[1])};
    } else {
      last_bounds_ = scan_state(particles_, model_->stable_dt_needs_acceleration()).bounds;
    }
    if (energy_limit_ < std::numeric_limits<double>::infinity() && !initial_energy_)
      initial_energy_ = energy();
  }
}

std::optional<Simulation::Energy> Simulation::energy() {
  if (!acceleration_current_) evaluate();
  if (ranks_) {
    // Rank 0's sums over every particle, with cells of its own over them (the same cells as the ranks'
    // where the grid was just built; else laid afresh, so the sums may differ in their last bits from
    // one process's), said to every rank; none gathered for a model without a potential (its own
    // particles' sum is nullopt on every rank alike).
    if (!model_->potential_energy(particles_, grid_)) return std::nullopt;
    std::optional<ParticleSet> all = gathered();
    std::array<double, 4> e = {0.0, 0.0, 0.0, 0.0};  // has a potential, kinetic, model, external
    if (all) {
      UniformGrid grid = grid_;
      grid.set_halo(nullptr), grid.set_cover(std::nullopt);
      grid.build(*all);
      if (const std::optional<double> model = model_->potential_energy(*all, grid)) {
        const double mass = model_->particle_mass();
        e = {1.0, measure(*all, mass).kinetic_energy, *model,
             external_potential_energy(*all, external_, mass)};
      }
    }
    std::string bytes(reinterpret_cast<const char*>(e.data()), sizeof e);
    broadcast_from(0, bytes);
    std::memcpy(e.data(), bytes.data(), sizeof e);
    if (e[0] == 0.0) return std::nullopt;
    return Energy{e[1], e[2], e[3]};
  }
  const std::optional<double> model = model_->potential_energy(particles_, grid_);
  if (!model) return std::nullopt;
  const double mass = model_->particle_mass();
  return Energy{measure(particles_, mass).kinetic_energy, *model,
                external_potential_energy(particles_, external_, mass)};
}

std::optional<FieldSample> Simulation::sample(const Vec3f& x) {
  if (!acceleration_current_) evaluate();
  if (ranks_) {
    // The rank that owns x's layer holds its neighbours (its own and its ghosts, every column of theirs
    // refreshed once after each step) in the one process's order, and says what it found.
    if (!ghosts_current_) {
      std::vector<float*> columns;
      for (auto* c : particles_.packed_columns(true)) columns.push_back(c->data());
      ranks_->halo().refresh(columns);
      ghosts_current_ = true;
    }
    const int owner = ranks_->owner_of_layer(grid_.coord(x[2], 2));
    std::string bytes;
    if (rank() == owner)
      if (const std::optional<FieldSample> s = model_->sample(particles_, grid_, x))
        bytes.assign(reinterpret_cast<const char*>(&*s), sizeof *s);
    broadcast_from(owner, bytes);
    if (bytes.empty()) return std::nullopt;
    FieldSample s;
    std::memcpy(&s, bytes.data(), sizeof s);
    return s;
  }
  return model_->sample(particles_, grid_, x);
}

double Simulation::stable_dt() {
  prepare();
  return model_->stable_dt(last_bounds_);
}

void Simulation::step(double dt) {
  prepare();
  if (last_good_) *last_good_ = particles_, last_good_own_ = own();
  // The integrator's own time is its total less the evaluations it called, which time themselves.
  auto evaluated = [this] {
    double s = 0.0;
    for (const auto& ph : profile_.phases())
      if (ph.name != "integrate") s += ph.seconds;
    return s;
  };
  const double evaluated_before = evaluated();
  const auto start = std::chrono::steady_clock::now();
  // Made here, not stored: a stored copy of `this` would dangle once the Simulation moved. With an
  // integrator whose last write is its last evaluation's `then`, the guard's scan of the new state runs
  // there, on each particle as it is finished; each evaluation starts the scan afresh, so the guard reads
  // the last one's.
  const bool scan = integrator_->ends_with_then();
  const Evaluate evaluate = [this, scan](ParticleSet& p, const Finish& before, const Finish& then) {
    evaluate_into(p, before, then, scan);
  };
  integrator_->advance(particles_, static_cast<float>(dt), evaluate);
  ghosts_current_ = false;
  model_->after_step(particles_, dt);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  profile_.add("integrate", total - (evaluated() - evaluated_before));
  acceleration_current_ = integrator_->ends_with_current_acceleration();
  time_ += dt;
  ++steps_;
  ScanPart whole;
  if (scan)
    for (const auto& slot : scan_parts_) whole.add(slot.part);
  if (ranks_)
    guard_ranks(dt, scan ? whole : own_scan(particles_));
  else
    guard(dt, scan ? scan_result(particles_, whole)
                   : scan_state(particles_, model_->stable_dt_needs_acceleration()));
}

void Simulation::guard(double dt, const StateScan& s) {
  if (std::optional<NumericalError> failure = guard_failure(particles_, dt, s)) throw *failure;
  last_bounds_ = s.bounds;
  if (initial_energy_ && steps_ % kEnergyEvery == 0) guard_energy(dt);
}

void Simulation::guard_ranks(double dt, ScanPart own) {
  std::array<double, 3> worst = {own.v2, own.a2, own.bad};
  max_over_ranks(worst);
  const StateBounds bounds{std::sqrt(worst[0]), std::sqrt(worst[1])};
  if (worst[2] > 0.0 || dt > guard_factor_ * model_->stable_dt(bounds)) {
    // As one process would say it, from every particle: rank 0's message on every rank.
    std::string message;
    long particle = -1;
    if (const std::optional<ParticleSet> all = gathered()) {
      ScanPart parts = own;
      parts.v2 = float(worst[0]), parts.a2 = float(worst[1]), parts.bad = float(worst[2]);
      if (const auto failure = guard_failure(*all, dt, scan_result(*all, parts)))
        message = failure->what(), particle = failure->particle;
    }
    message += fmt::format("\n{}", particle);
    broadcast_from(0, message);
    const std::size_t cut = message.rfind('\n');
    if (cut > 0) throw NumericalError(message.substr(0, cut), steps_, std::stol(message.substr(cut + 1)));
  }
  last_bounds_ = bounds;
  if (initial_energy_ && steps_ % kEnergyEvery == 0) guard_energy(dt);
}

std::optional<NumericalError> Simulation::guard_failure(const ParticleSet& p, double dt,
                                                        const StateScan& s) const {
  if (s.first_bad != StateScan::npos) {
    const std::size_t i = s.first_bad;
    const bool position = !std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]);
    return NumericalError(fmt::format("step {}, t = {:.6g} s: particle {} has a non-finite {} (dt = {:g} s; "
                                      "the model's stable step at the state before was {:.3g} s)",
                                      steps_, time_, p.id[i], position ? "position" : "velocity", dt,
                                      model_->stable_dt(last_bounds_)),
                          steps_, long(p.id[i]));
  }
  const double stable = model_->stable_dt(s.bounds);
  if (dt > guard_factor_ * stable) {
    std::string extremes =
        fmt::format("|v| max {:.3g} m/s at particle {}", s.bounds.max_speed, p.id[fastest(p)]);
    if (model_->stable_dt_needs_acceleration())
      extremes += fmt::format(", |a| max {:.3g} m/s^2 at particle {}", s.bounds.max_acceleration,
                              p.id[most_accelerated(p)]);
    return NumericalError(
        fmt::format("step {}, t = {:.6g} s: dt = {:g} s is more than {:g} times the model's stable step "
                    "{:.3g} s at this state ({})",
                    steps_, time_, dt, guard_factor_, stable, extremes),
        steps_,
        long(p.id[model_->stable_dt_needs_acceleration() && s.bounds.max_acceleration > 0.0
                      ? most_accelerated(p)
                      : fastest(p)]));
  }
  return std::nullopt;
}

// Evaluates now where the next step would have (an integrator that does not end with the acceleration at
// the new state), so the check costs the energy sums alone.
void Simulation::guard_energy(double dt) {
  const Energy& e0 = *initial_energy_;
  const double now = energy()->total();
  const double in_play = e0.kinetic + std::abs(e0.model) + std::abs(e0.external);
  if (now - e0.total() > energy_limit_ * in_play)
    throw NumericalError(
        fmt::format(
            "step {}, t = {:.6g} s: the total energy has grown from {:.6g} J to {:.6g} J, more than {:g} "
            "times the {:.3g} J in play at the start, which this model's forces never add: {} is unstable at "
            "dt = {:g} s (the model's stable step at this state is {:.3g} s)",
            steps_, time_, e0.total(), now, energy_limit_, in_play, integrator_->name(), dt,
            model_->stable_dt(last_bounds_)),
        steps_);
}

Simulation make_simulation(const Scene& scene, const Registry& registry, ParticleSet particles) {
  const ModelEntry* model = registry.find_model(scene.model);
  const IntegratorEntry* integrator = registry.find_integrator(scene.integrator);
  if (!model || !integrator)
    throw InputError(fmt::format("{}: model or integrator not registered", scene.source));
  std::optional<float> skin;
  if (scene.skin) skin = float(*scene.skin);
  return Simulation(std::move(particles), model->make(scene.model_parameters),
                    integrator->make(scene.integrator_parameters), external_of(scene), skin);
}

double next_dt(const Scene& scene, Simulation& sim) {
  const double dt = scene.auto_dt ? scene.dt_safety * sim.stable_dt() : scene.dt;
  return scene.end_time ? std::min(dt, *scene.end_time - sim.time()) : dt;
}

bool run_done(const Scene& scene, const Simulation& sim) {
  // Within 1e-12 of end_time is on it: the time is a sum of doubles.
  return sim.steps_done() >= scene.steps || (scene.end_time && sim.time() >= *scene.end_time * (1.0 - 1e-12));
}

}  // namespace forcelab
