// The validation cases. Each derives its reference from the scene's own parameters, so a sweep that
// changes dt, spacing or stiffness is measured against the right solution.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <sstream>

#include <fmt/core.h>

#include "core/error.h"
#include "engine/probes.h"
#include "engine/simulation.h"
#include "validation/validation.h"

namespace forcelab {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Runs the scene's steps (at the scene's dt, or with dt = "auto" at dt_safety times the stable step of each
// state), calling observe(sim, dt) after each, until the steps are done, observe returns false
// or the run guard stops the run (its message goes to the result); times the loop. The result's metrics
// are left to the caller.
template <class Observe>
CaseResult run_scene(Simulation& sim, const Scene& scene, Observe&& observe) {
  CaseResult r;
  r.particles = sim.particles().size();
  const auto start = std::chrono::steady_clock::now();
  try {
    run_to_end(scene, sim, [&](double dt) {
      ++r.steps;
      return observe(sim, dt);
    });
  } catch (const NumericalError& e) {
    r.failure = e.what();
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.simulated_seconds = sim.time();
  return r;
}

// A run the guard stopped measures nothing.
CaseResult with_nan_metrics(CaseResult r, std::size_t count) {
  r.metrics.assign(count, kNaN);
  return r;
}

double model_param(const Scene& scene, const char* name) {
  return param(scene.model_parameters, name);
}

void require_model(const Scene& scene, const char* model, const char* case_name) {
  if (scene.model != model)
    throw InputError(
        fmt::format("{}: the {} case needs model {}, not {}", scene.source, case_name, model, scene.model));
}

// The separation of the two particles and its rate, from the relative position and velocity.
struct PairState {
  double d, rate;
};
PairState pair_state(const ParticleSet& p) {
  if (p.size() != 2) throw InputError("a pair case needs exactly two particles");
  const double dx = double(p.x[1]) - p.x[0], dy = double(p.y[1]) - p.y[0], dz = double(p.z[1]) - p.z[0];
  const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double dvx = double(p.vx[1]) - p.vx[0], dvy = double(p.vy[1]) - p.vy[0],
               dvz = double(p.vz[1]) - p.vz[0];
  return {d, (dx * dvx + dy * dvy + dz * dvz) / d};
}

// Spring pair. The overlap delta = d0 - d of a head-on contact obeys m delta'' = -k delta - c delta' with
// m = M/2, so it lasts pi / w_d (w_d = w0 sqrt(1 - zeta^2), w0 = sqrt(k/m), zeta = c / (2 sqrt(k m))) and
// the relative speed comes back scaled by e = exp(-zeta pi / sqrt(1 - zeta^2)). The contact's start and
// end are found by linear interpolation of d(t) across d0.
CaseResult spring_pair(const Scene& scene, const Registry& registry) {
  require_model(scene, "spring_mass", "spring_pair");
  const double d0 = 2.0 * model_param(scene, "particle_radius");
  const double k = model_param(scene, "stiffness"), c = model_param(scene, "damping");
  const double m = 0.5 * model_param(scene, "particle_mass");
  const double zeta = c / (2.0 * std::sqrt(k * m));
  if (!(k > 0.0) || zeta >= 1.0)
    throw InputError(fmt::format(
        "{}: the spring_pair case needs k > 0 and an underdamped contact (zeta = {:g})", scene.source, zeta));
  const double wd = std::sqrt(k / m) * std::sqrt(1.0 - zeta * zeta);
  const double e = std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));

  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  const double impact = std::abs(pair_state(sim.particles()).rate);
  double start = -1.0, end = -1.0, previous = pair_state(sim.particles()).d - d0;
  CaseResult r = run_scene(sim, scene, [&](const Simulation& s, double dt) {
    const double g = pair_state(s.particles()).d - d0;
    const double t_cross = s.time() - dt * g / (g - previous);  // where the chord crosses 0
    if (previous >= 0.0 && g < 0.0) start = t_cross;
    if (previous < 0.0 && g >= 0.0) end = t_cross;
    previous = g;
    return end < 0.0;
  });
  const bool done = r.failure.empty() && start >= 0.0 && end > start;
  const double rebound = std::abs(pair_state(sim.particles()).rate);
  r.metrics = {done ? std::abs((end - start) * wd / std::numbers::pi - 1.0) : kNaN,
               done ? std::abs(rebound / (e * impact) - 1.0) : kNaN};
  return r;
}

// Harmonic oscillator. Two particles in contact under spring and cohesion: along the line of centres
// d'' = -w^2 (d - d*), w^2 = 2 (k + alpha) / M, d* = k d0 / (k + alpha), while d < d0. From (d_0, d'_0):
// d(t) = d* + (d_0 - d*) cos(w t) + (d'_0 / w) sin(w t). The error is |(d, d'/w) - exact| over the
// amplitude, at the end of the run.
CaseResult oscillator(const Scene& scene, const Registry& registry) {
  require_model(scene, "spring_mass", "oscillator");
  const double d0 = 2.0 * model_param(scene, "particle_radius");
  const double k = model_param(scene, "stiffness"), alpha = model_param(scene, "attraction");
  const double M = model_param(scene, "particle_mass");
  if (model_param(scene, "damping") != 0.0 || !(k + alpha > 0.0))
    throw InputError(
        fmt::format("{}: the oscillator case needs damping = 0 and k + attraction > 0", scene.source));
  const double w = std::sqrt(2.0 * (k + alpha) / M), rest = k * d0 / (k + alpha);

  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  const PairState s0 = pair_state(sim.particles());
  const double x0 = s0.d - rest, u0 = s0.rate / w, amplitude = std::hypot(x0, u0);
  bool in_contact = true;
  CaseResult r = run_scene(sim, scene, [&](const Simulation& s, double) {
    in_contact = in_contact && pair_state(s.particles()).d < d0;
    return true;
  });
  const double t = sim.time();
  const PairState s = pair_state(sim.particles());
  const double ex = s.d - rest - (x0 * std::cos(w * t) + u0 * std::sin(w * t));
  const double eu = s.rate / w - (-x0 * std::sin(w * t) + u0 * std::cos(w * t));
  r.metrics = {r.failure.empty() && in_contact ? std::hypot(ex, eu) / amplitude : kNaN};
  return r;
}

// Evaluates the final state (so density and pressure are those of the final positions, whatever the
// integrator left) and returns the model's density and pressure columns.
struct Fields {
  std::span<const float> density, pressure;
};
Fields final_fields(Simulation& sim) {
  sim.evaluate();
  const ParticleSet& p = sim.particles();
  const std::size_t rho = p.find_column("density"), pr = p.find_column("pressure");
  if (rho == ParticleSet::npos || pr == ParticleSet::npos)
    throw InputError("this case needs a model with density and pressure (sph)");
  return {p.column(rho), p.column(pr)};
}

// Hydrostatic column: the pressure of a column at rest against the model's equation of state integrated
// up from dp/dz = -rho g, p = 0 at the free surface z_s, at depth d = z_s - z:
//   sph (p = p_rest + k_gas (rho - rho_rest)):  rho = rho_rest exp(g d / k_gas),  p = k_gas (rho - rho_rest);
//   wcsph (Tait, p = B ((rho / rho0)^7 - 1)):    p = B ((1 + (6/7) rho0 g d / B)^(7/6) - 1),
// the latter within 0.1% of rho0 g d at the cases' depths (rho0 g d / B = 7 g d / c0^2). The surface is
// taken from the column itself, half a layer above its top layer: z_s = z_top + s/2, with s = (M /
// rho_rest)^(1/3) and z_top the mean height of the interior particles within s/2 of the highest. (The mass
// over the floor would place it too high for sph between penalty walls: the particles next to the walls
// read low densities and pack closer, so the interior holds less than its share; docs/validation.md.)
// The column stands on block 0's floor and between its side faces: for sph those are the domain's walls,
// for a model with boundary particles the tank's inner faces.
// Metrics, at the end, over the interior (more than the model's reach from the floor and the sides, and
// deeper than 2 s): the pressure's RMS error over the exact pressure at the floor, and the mean relative
// density error; the pressure error again with the plain mass-based surface (z_s from the column's mass
// over the floor); and over every fluid particle, with its pressure averaged over the run's second half
// (against the acoustic ringing of a weakly compressible column), by layers of thickness s below the top
// one: the largest relative error of a layer's mean pressure, and the same over the particles within 2 s
// of a side face alone (next to the walls).
CaseResult hydrostatic(const Scene& scene, const Registry& registry) {
  const bool tait = scene.model == "wcsph";
  if (!tait) require_model(scene, "sph", "hydrostatic");
  const double rho0 = model_param(scene, "rest_density"), M = model_param(scene, "particle_mass");
  const double kgas = tait ? 0.0 : model_param(scene, "gas_stiffness");
  const double p_rest = tait ? 0.0 : model_param(scene, "rest_pressure");
  const double c0 = tait ? model_param(scene, "sound_speed") : 0.0, B = c0 * c0 * rho0 / 7.0;
  const double g = std::abs(scene.gravity[2]);
  if (!(tait || kgas > 0.0) || !(g > 0.0) || scene.gravity[0] != 0.0 || scene.gravity[1] != 0.0)
    throw InputError(
        fmt::format("{}: the hydrostatic case needs gravity along -z (and for sph k_gas > 0)", scene.source));
  if (tait && scene.blocks.empty())
    throw InputError(scene.source + ": the hydrostatic case needs the column as block 0");
  auto rho_exact = [&](double depth) {
    return tait ? rho0 * std::pow(1.0 + (6.0 / 7.0) * rho0 * g * depth / B, 1.0 / 6.0)
                : rho0 * std::exp(g * depth / kgas);
  };
  auto p_exact = [&](double depth) {
    return tait ? B * (std::pow(1.0 + (6.0 / 7.0) * rho0 * g * depth / B, 7.0 / 6.0) - 1.0)
                : kgas * (rho_exact(depth) - rho0);
  };
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  const std::size_t pressure_column = sim.particles().find_column("pressure");
  if (pressure_column == ParticleSet::npos)
    throw InputError("this case needs a model with density and pressure (sph)");
  const double half = 0.5 * (scene.end_time ? *scene.end_time : double(scene.steps) * scene.dt);
  std::vector<double> mean_pressure(sim.particles().size(), 0.0);
  long samples = 0;
  CaseResult r = run_scene(sim, scene, [&](const Simulation& s, double) {
    if (s.time() > half) {
      const ParticleSet& q = s.particles();  // by id: the grid reorders the particles
      const auto pr = q.column(pressure_column);
      for (std::size_t i = 0; i < q.size(); ++i) mean_pressure[q.id[i]] += double(pr[i]) - p_rest;
      ++samples;
    }
    return true;
  });
  if (!r.failure.empty()) return with_nan_metrics(r, 5);
  const Fields f = final_fields(sim);
  const ParticleSet& p = sim.particles();
  const float* kind = p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
  auto fluid = [&](std::size_t i) { return !kind || kind[i] == float(std::uint8_t(Kind::kFluid)); };
  // The column's floor and side faces, and the reach within which a neighbourhood is cut off.
  Vec3d lo = scene.domain_min, hi = scene.domain_max;
  if (tait) {
    const Block& b = scene.blocks[0];
    for (int k = 0; k < 3; ++k) lo[k] = b.min[k], hi[k] = b.min[k] + double(b.count[k]) * b.spacing;
  }
  const double h = tait ? double(sim.model().interaction_radius()) : model_param(scene, "kernel_length");
  const double floor = lo[2], s = std::cbrt(M / rho0);
  auto interior = [&](std::size_t i) {  // more than h from the floor and the side walls
    return fluid(i) && double(p.z[i]) - floor > h && double(p.x[i]) - lo[0] > h &&
           hi[0] - double(p.x[i]) > h && double(p.y[i]) - lo[1] > h && hi[1] - double(p.y[i]) > h;
  };
  double z_max = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (interior(i)) z_max = std::max(z_max, double(p.z[i]));
  double top = 0.0;
  long n_top = 0, n_fluid = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (interior(i) && double(p.z[i]) > z_max - 0.5 * s) top += double(p.z[i]), ++n_top;
    n_fluid += fluid(i);
  }
  const double zs = top / double(n_top) + 0.5 * s - floor;  // NaN without interior particles: n = 0 below
  // The plain mass-based surface: the height at which the profile holds the column's mass over the floor,
  // N M / A = integral of rho dz; sph: rho_rest (k_gas / g) (exp(g z_s / k_gas) - 1); Tait: rho0 z_s to
  // within the 0.1% of its compression.
  const double area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
  const double zs_mass = tait ? double(n_fluid) * M / (area * rho0)
                              : kgas / g * std::log1p(g * double(p.size()) * M / (area * rho0 * kgas));
  // The pressure RMS error over the exact pressure at the floor, and the mean relative density error, over
  // the interior below the surface z_s.
  auto errors = [&](double z_surface) -> std::array<double, 2> {
    const double p_floor = tait ? p_exact(z_surface) : kgas * rho0 * std::expm1(g * z_surface / kgas);
    double sq = 0.0, rel = 0.0;
    long n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double depth = z_surface - (double(p.z[i]) - floor);
      if (!interior(i) || depth <= 2.0 * s) continue;
      const double e = double(f.pressure[i]) - p_rest - p_exact(depth);
      sq += e * e;
      rel += std::abs(f.density[i] / rho_exact(depth) - 1.0);
      ++n;
    }
    if (!(n > 0 && z_surface > 0.0)) return {kNaN, kNaN};
    return {std::sqrt(sq / double(n)) / p_floor, rel / double(n)};
  };
  // The worst layer below the top one, of the particles for which near(i) holds: each layer's summed mean
  // pressure against its summed exact pressure.
  auto worst_layer = [&](auto&& near) {
    std::map<long, std::array<double, 2>> layers;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double depth = zs - (double(p.z[i]) - floor);
      if (!fluid(i) || !near(i) || !(depth > s)) continue;
      auto& l = layers[long(std::floor(depth / s))];
      l[0] += mean_pressure[p.id[i]] / double(samples), l[1] += p_exact(depth);
    }
    double worst = layers.empty() || samples == 0 ? kNaN : 0.0;
    for (const auto& [k, l] : layers) worst = std::max(worst, std::abs(l[0] / l[1] - 1.0));
    return worst;
  };
  const auto at_top = errors(zs), at_mass = errors(zs_mass);
  const double all = worst_layer([](std::size_t) { return true; });
  const double walls = worst_layer([&](std::size_t i) {
    const double x = double(p.x[i]), y = double(p.y[i]);
    return std::min({x - lo[0], hi[0] - x, y - lo[1], hi[1] - y}) < 2.0 * s;
  });
  r.metrics = {at_top[0], at_top[1], at_mass[0], all, walls};
  return r;
}

// The largest coordinate c (x or z) among the particles listed in order with another listed particle
// within radius, so that one stray particle does not count; order is sorted in place. NaN if none.
double leading(const ParticleSet& p, const Column& c, double radius, std::vector<std::uint32_t>& order) {
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return c[a] > c[b]; });
  const double r2 = radius * radius;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t i = order[k];
    auto near = [&](std::size_t q) {
      const std::uint32_t j = order[q];
      const double dx = double(p.x[j]) - p.x[i], dy = double(p.y[j]) - p.y[i], dz = double(p.z[j]) - p.z[i];
      return dx * dx + dy * dy + dz * dz < r2;
    };
    // The particles ahead of i have no neighbour, so none of them is i's: look behind only.
    for (std::size_t q = k + 1; q < order.size() && double(c[i]) - c[order[q]] < radius; ++q)
      if (near(q)) return c[i];
  }
  return kNaN;
}

// Whether particle i is fluid (a tank's boundary particles are no part of the water's front or column).
bool is_fluid(const float* kind, std::uint32_t i) {
  return !kind || kind[i] == float(std::uint8_t(Kind::kFluid));
}
const float* kinds_of(const ParticleSet& p) {
  return p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
}

// The surge front: the largest x among fluid particles with another within radius.
double front(const ParticleSet& p, double radius, std::vector<std::uint32_t>& order) {
  const float* kind = kinds_of(p);
  order.clear();
  for (std::uint32_t i = 0; i < p.size(); ++i)
    if (is_fluid(kind, i)) order.push_back(i);
  return leading(p, p.x, radius, order);
}

// The residual column's height: the highest fluid particle (with a neighbour, as front's) within radius of
// the back wall at x = wall.
double column_height(const ParticleSet& p, double wall, double radius, std::vector<std::uint32_t>& order) {
  const float* kind = kinds_of(p);
  order.clear();
  for (std::uint32_t i = 0; i < p.size(); ++i)
    if (is_fluid(kind, i) && double(p.x[i]) - wall < radius) order.push_back(i);
  return leading(p, p.z, radius, order);
}

constexpr double kEarly = 5.0;  // the T = t sqrt(2 g / a) up to which the headline errors are taken

// One measured series against its reference points (T, Z): Z = value / length at t = T * t_of_T, the value
// interpolated linearly between the two steps that straddle each point.
struct Series {
  Series(std::vector<FrontPoint> ref, double t_per_T, double per)
      : reference(std::move(ref)), t_of_T(t_per_T), length(per) {}
  std::vector<FrontPoint> reference;
  double t_of_T, length;
  std::size_t next = 0;  // the next reference point to reach
  double t_before = 0.0, value_before = kNaN, sum = 0.0, sum_early = 0.0;
  long points = 0, early = 0;
  std::vector<std::array<double, 2>> curve;

  bool done() const { return next >= reference.size(); }
  // Whether this step or the next reaches the next point, so that value must be measured now.
  bool due(double t, double dt) const { return !done() && t + dt >= reference[next].T * t_of_T; }
  void record(double t, double value, double t_early) {
    for (; !done() && reference[next].T * t_of_T <= t; ++next) {
      const double tk = reference[next].T * t_of_T;
      const double vk = t_before < tk && std::isfinite(value_before)
                            ? value_before + (value - value_before) * (tk - t_before) / (t - t_before)
                            : value;
      const double e = vk / length / reference[next].Z - 1.0;
      curve.push_back({reference[next].T, vk / length});
      sum += e * e;
      ++points;
      if (tk <= t_early) sum_early += std::abs(e), ++early;
    }
    t_before = t, value_before = value;
  }
  // The mean |error| over the points up to t_early, NaN unless the run reached every one of them.
  double early_error(bool ok, double t_early) const {
    const auto due_early = std::count_if(reference.begin(), reference.end(),
                                         [&](const FrontPoint& q) { return q.T * t_of_T <= t_early; });
    return ok && early > 0 && early == due_early ? sum_early / double(early) : kNaN;
  }
  double rms(bool ok) const { return ok && points > 0 ? std::sqrt(sum / double(points)) : kNaN; }
};

// Dam break: the surge front Z = z / a against T = t sqrt(2 g / a) (a the column's width, block 0's x
// extent), and with a height reference the residual column's height eta = h / (n^2 a) against tau = t
// sqrt(g / a) (n^2 a its initial height). Metrics: the front's mean |error| up to T = kEarly, its rms over
// every point, and the height's mean |error| up to the same time.
CaseResult dam_break(const Scene& scene, const Registry& registry, const char* front_file,
                     const char* height_file) {
  if (scene.blocks.empty())
    throw InputError(scene.source + ": the dam_break case needs the column as block 0");
  const Block& column = scene.blocks[0];
  const double a = double(column.count[0]) * column.spacing, g = std::abs(scene.gravity[2]);
  const double height0 = double(column.count[2]) * column.spacing;
  const double radius = 2.0 * column.spacing, t_early = kEarly / std::sqrt(2.0 * g / a);
  const auto folder = std::filesystem::path(scene.source).parent_path();
  Series front_series{read_front_reference((folder / front_file).string()), 1.0 / std::sqrt(2.0 * g / a), a};
  Series height_series{
      height_file ? read_reference((folder / height_file).string(), "tau,eta") : std::vector<FrontPoint>{},
      1.0 / std::sqrt(g / a), height0};
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  std::vector<std::uint32_t> order;
  CaseResult r = run_scene(sim, scene, [&](const Simulation& s, double dt) {
    const double t = s.time();
    if (front_series.due(t, dt)) front_series.record(t, front(s.particles(), radius, order), t_early);
    if (height_series.due(t, dt))
      height_series.record(t, column_height(s.particles(), column.min[0], radius, order), t_early);
    return !front_series.done() || !height_series.done();
  });
  const bool ok = r.failure.empty();
  r.metrics = {front_series.early_error(ok, t_early), front_series.rms(ok)};
  if (height_file) r.metrics.push_back(height_series.early_error(ok, t_early));
  if (ok) r.curve = std::move(front_series.curve);
  return r;
}

// Resting block. The interior (particles at least two spacings inside the block's faces at the start)
// should stay at rho_rest; the SPH volume sum_i M / rho_i should not drift. Reports the interior's mean
// |rho / rho_rest - 1| and |V / V_0 - 1| at the end.
CaseResult resting_block(const Scene& scene, const Registry& registry) {
  require_model(scene, "sph", "resting_block");
  if (scene.blocks.size() != 1) throw InputError(scene.source + ": the resting_block case needs one block");
  const double rho0 = model_param(scene, "rest_density"), M = model_param(scene, "particle_mass");
  const Block& b = scene.blocks[0];
  ParticleSet initial = make_particles(scene);
  std::vector<char> interior(initial.size());
  for (std::size_t i = 0; i < initial.size(); ++i) {
    const double pos[3] = {initial.x[i], initial.y[i], initial.z[i]};
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      const double lo = b.min[k], hi = b.min[k] + double(b.count[k]) * b.spacing;
      inside = inside && pos[k] - lo > 2.0 * b.spacing && hi - pos[k] > 2.0 * b.spacing;
    }
    interior[initial.id[i]] = inside;
  }
  Simulation sim = make_simulation(scene, registry, std::move(initial));
  auto volume = [&](std::span<const float> rho) {
    double v = 0.0;
    for (float x : rho) v += M / double(x);
    return v;
  };
  const double v0 = volume(final_fields(sim).density);
  CaseResult r = run_scene(sim, scene, [](const Simulation&, double) { return true; });
  if (!r.failure.empty()) return with_nan_metrics(r, 2);
  const Fields f = final_fields(sim);
  const ParticleSet& p = sim.particles();
  double rel = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (interior[p.id[i]]) rel += std::abs(double(f.density[i]) / rho0 - 1.0), ++n;
  const bool ok = r.failure.empty() && n > 0;
  r.metrics = {ok ? rel / double(n) : kNaN, ok ? std::abs(volume(f.density) / v0 - 1.0) : kNaN};
  return r;
}

// A table of numbers beside a scene: '#' comments, the header line, then rows of as many numbers.
std::vector<std::vector<double>> read_table(const std::string& path, const std::string& header) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the reference", path));
  const std::size_t columns = std::size_t(std::count(header.begin(), header.end(), ',')) + 1;
  std::vector<std::vector<double>> rows;
  bool seen = false;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    if (!seen) {
      if (line != header)
        throw InputError(fmt::format("{}:{}: expected the header {}", path, number, header));
      seen = true;
      continue;
    }
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) {
      char* end = nullptr;
      row.push_back(std::strtod(cell.c_str(), &end));
      if (end == cell.c_str() || *end || !std::isfinite(row.back()))
        throw InputError(fmt::format("{}:{}: '{}' is not a number", path, number, cell));
    }
    if (row.size() != columns)
      throw InputError(fmt::format("{}:{}: expected {} numbers: '{}'", path, number, columns, line));
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw InputError(fmt::format("{}: no reference rows", path));
  return rows;
}

// The scene's probe of that name (for the cases that score probes).
const Probe& probe_named(const Scene& scene, const std::string& name, const char* case_name) {
  for (const Probe& p : scene.probes)
    if (p.name == name) return p;
  throw InputError(fmt::format("{}: the {} case needs a [[probe]] named {}", scene.source, case_name, name));
}

// A probe's values averaged over bins of `width` seconds of simulated time (the runs' steps are shorter
// than the experiments' sampling, and a single step's value at a point is noisy): each bin's mean and its
// centre, for the bins the run has completed.
struct Binned {
  explicit Binned(double bin_width) : width(bin_width) {}
  double width;
  std::vector<double> centre, mean;
  double sum = 0.0;
  long count = 0, bin = 0;
  void add(double t, double value) {
    const long b = long(std::floor(t / width));
    if (b != bin && count > 0) {
      centre.push_back((double(bin) + 0.5) * width), mean.push_back(sum / double(count));
      sum = 0.0, count = 0;
    }
    bin = b, sum += value, ++count;
  }
  // The largest bin's mean and centre (NaN without bins).
  std::pair<double, double> peak() const {
    if (mean.empty()) return {kNaN, kNaN};
    const auto at = std::size_t(std::max_element(mean.begin(), mean.end()) - mean.begin());
    return {mean[at], centre[at]};
  }
};

// y(t) by linear interpolation in a table's columns t (ascending) and y; NaN outside it.
double interpolate(const std::vector<std::vector<double>>& rows, std::size_t y, double t) {
  const auto after = std::lower_bound(rows.begin(), rows.end(), t,
                                      [](const std::vector<double>& r, double v) { return r[0] < v; });
  if (after == rows.begin() || after == rows.end()) return kNaN;
  const auto& b = *after;
  const auto& a = *(after - 1);
  return a[y] + (b[y] - a[y]) * (t - a[0]) / (b[0] - a[0]);
}

double rest_density_of(const Scene& scene) {
  const auto it = scene.model_parameters.find("rest_density");
  return it == scene.model_parameters.end() ? 1000.0 : it->second;
}

// Lobovsky et al. (2014), H = 300 mm: the pressure at sensor 1 (the probe "sensor1", 3 mm up the impact
// wall) in bins of 1 ms, against the median of their 100 repetitions, as P = p / (rho g H) against T =
// t sqrt(g / H) (H: block 0's height). Metrics: the relative errors of the first impact's peak P and of its
// T (the largest bin's, over the run; their peak: T = 2.46, P = 2.66).
CaseResult lobovsky(const Scene& scene, const Registry& registry) {
  if (scene.blocks.empty())
    throw InputError(scene.source + ": the lobovsky_2014 case needs the column as block 0");
  const Probe& sensor = probe_named(scene, "sensor1", "lobovsky_2014");
  const double H = double(scene.blocks[0].count[2]) * scene.blocks[0].spacing, g = std::abs(scene.gravity[2]);
  const auto folder = std::filesystem::path(scene.source).parent_path();
  const auto ref = read_table((folder / "lobovsky_2014_sensor1.csv").string(), "T,P_median,P_2_5,P_97_5");
  const auto top = std::max_element(ref.begin(), ref.end(), [](auto& a, auto& b) { return a[1] < b[1]; });
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  require_probes(sim, {sensor});
  Binned p{0.001};
  CaseResult r = run_scene(sim, scene, [&](Simulation& s, double) {
    p.add(s.time(), measure_probes(s, {sensor})[0]);
    return true;
  });
  if (!r.failure.empty()) return with_nan_metrics(r, 2);
  const auto [peak, at] = p.peak();
  const double scale = rest_density_of(scene) * g * H, T = at * std::sqrt(g / H);
  r.metrics = {std::abs(peak / scale / (*top)[1] - 1.0), std::abs(T / (*top)[0] - 1.0)};
  for (std::size_t k = 0; k < p.mean.size(); ++k)
    r.curve.push_back({p.centre[k] * std::sqrt(g / H), p.mean[k] / scale});
  return r;
}

// SPHERIC Test 2 (Kleefsman et al. 2005): the water heights H2 and H4 (probes "H2", "H4") in bins of
// 10 ms and the pressure P1 on the box (probe "P1") in bins of 1 ms, against the experiment over the
// simulated time. Metrics: each height's mean |error| over its bins, over the experiment's largest height at
// that probe; and the relative error of P1's peak.
CaseResult spheric_test2(const Scene& scene, const Registry& registry) {
  const Probe &h2 = probe_named(scene, "H2", "spheric_test2"),
              &h4 = probe_named(scene, "H4", "spheric_test2"),
              &p1 = probe_named(scene, "P1", "spheric_test2");
  const auto folder = std::filesystem::path(scene.source).parent_path();
  const auto ref = read_table((folder / "kleefsman_2005_spheric_test2.csv").string(), "t,P1,H2,H4");
  Simulation sim = make_simulation(scene, registry, make_particles(scene));
  require_probes(sim, {p1});
  Binned pressure{0.001}, height2{0.01}, height4{0.01};
  long bin = -1;
  CaseResult r = run_scene(sim, scene, [&](Simulation& s, double) {
    const double t = s.time();
    pressure.add(t, measure_probes(s, {p1})[0]);
    if (const long b = long(std::floor(t / 0.002)); b != bin) {  // the heights every 2 ms
      bin = b;
      const auto h = measure_probes(s, {h2, h4});
      height2.add(t, h[0]), height4.add(t, h[1]);
    }
    return true;
  });
  if (!r.failure.empty()) return with_nan_metrics(r, 3);
  auto height_error = [&](const Binned& b, std::size_t column) {
    double sum = 0.0, largest = 0.0;
    long n = 0;
    for (std::size_t k = 0; k < b.mean.size(); ++k) {
      const double want = interpolate(ref, column, b.centre[k]);
      if (std::isnan(want)) continue;
      sum += std::abs(b.mean[k] - want), ++n;
    }
    for (const auto& row : ref)
      if (row[0] <= sim.time()) largest = std::max(largest, row[column]);
    return n > 0 && largest > 0.0 ? sum / double(n) / largest : kNaN;
  };
  double p_max = 0.0;
  for (const auto& row : ref)
    if (row[0] <= sim.time()) p_max = std::max(p_max, row[1]);
  r.metrics = {height_error(height2, 2), height_error(height4, 3),
               p_max > 0.0 ? std::abs(pressure.peak().first / p_max - 1.0) : kNaN};
  for (std::size_t k = 0; k < height2.mean.size(); ++k)
    r.curve.push_back({height2.centre[k], height2.mean[k]});
  return r;
}
}  // namespace

std::vector<FrontPoint> read_front_reference(const std::string& path) {
  return read_reference(path, "T,Z");
}

std::vector<FrontPoint> read_reference(const std::string& path, const std::string& header_line) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the reference", path));
  std::vector<FrontPoint> points;
  std::string line;
  bool header = false;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line.rfind(header_line, 0) != 0)
        throw InputError(fmt::format("{}:{}: expected the header {}", path, number, header_line));
      header = true;
      continue;
    }
    std::istringstream row(line);
    FrontPoint q{};
    char comma = 0;
    if (!(row >> q.T >> comma >> q.Z) || comma != ',' || !(q.T > 0.0) || !(q.Z > 0.0))
      throw InputError(
          fmt::format("{}:{}: expected {} with positive numbers: '{}'", path, number, header_line, line));
    if (!points.empty() && q.T <= points.back().T)
      throw InputError(fmt::format("{}:{}: the first column must increase", path, number));
    points.push_back(q);
  }
  if (points.empty()) throw InputError(fmt::format("{}: no reference points", path));
  return points;
}

namespace {
// A dam break judged by its surge front (and, with a height file, its column's height) against published
// points beside its scene: 3% on the front, 5% on the height.
ValidationCase dam_break_case(const char* name, const char* description, const char* front,
                              const char* height, bool chooses_setting) {
  ValidationCase c{name,
                   description,
                   {"front_error", "front_error_rms"},
                   [=](const Scene& s, const Registry& r) { return dam_break(s, r, front, height); },
                   {{"front_error", 0.03}},
                   chooses_setting,
                   front};
  if (height) {
    c.metrics.push_back("height_error");
    c.targets.emplace_back("height_error", 0.05);
  }
  return c;
}
}  // namespace

std::string scene_path(const std::string& dir, const std::string& name, const std::string& model) {
  const std::string own = dir + "/" + name + "." + model + ".toml";
  return std::filesystem::exists(own) ? own : dir + "/" + name + ".toml";
}

const std::vector<ValidationCase>& validation_cases() {
  // Targets, the accuracy asked of a recommended setting: 3% on the dam breaks' fronts and 5% on their
  // heights against the experiments; on the hydrostatic pressure, whose profile is exact, 2% in the interior
  // and 1% on every layer's, next to the walls included.
  static const std::vector<ValidationCase> cases = {
      {"spring_pair",
       "head-on contact against the linear spring-dashpot solution",
       {"duration_error", "restitution_error"},
       spring_pair},
      {"oscillator",
       "a pair held in contact by cohesion: the exact harmonic solution",
       {"state_error"},
       oscillator},
      {"hydrostatic",
       "a settled column against the equation of state's exponential profile",
       {"pressure_error", "density_error", "pressure_error_mass_surface", "layer_pressure_error",
        "wall_pressure_error"},
       hydrostatic,
       {{"pressure_error", 0.02},
        {"pressure_error_mass_surface", 0.02},
        {"layer_pressure_error", 0.01},
        {"wall_pressure_error", 0.01}}},
      dam_break_case("dam_break",
                     "the surge front and the column's height against Martin & Moyce (1952), their 2.25 in "
                     "column",
                     "martin_moyce_1952_surge_front.csv", "martin_moyce_1952_column_height.csv", true),
      dam_break_case("dam_break_small",
                     "the surge front against Martin & Moyce (1952), their 1.125 in column",
                     "martin_moyce_1952_surge_front_small.csv", nullptr, false),
      dam_break_case("dam_break_ko", "the surge front against Koshizuka & Oka (1996), a 0.146 m column",
                     "koshizuka_oka_1996_surge_front.csv", nullptr, false),
      {"resting_block",
       "a block at rest in zero gravity: interior density and volume drift",
       {"density_error", "volume_drift"},
       resting_block},
      // Targets: those of the accurate model the framework is built for (within 10% of the median
      // experiment's peak and 5% of its time; 10% on the heights, 15% on the box's peak pressure).
      {"lobovsky_2014",
       "the impact-wall pressure at sensor 1 against Lobovsky et al. (2014), H = 300 mm: its peak and time",
       {"peak_pressure_error", "peak_time_error"},
       lobovsky,
       {{"peak_pressure_error", 0.10}, {"peak_time_error", 0.05}}},
      {"spheric_test2",
       "SPHERIC Test 2 (Kleefsman et al. 2005): heights H2 and H4 and the box's pressure P1",
       {"h2_error", "h4_error", "p1_peak_error"},
       spheric_test2,
       {{"h2_error", 0.10}, {"h4_error", 0.10}, {"p1_peak_error", 0.15}}},
  };
  return cases;
}

const ValidationCase* find_case(const std::string& name) {
  for (const auto& c : validation_cases())
    if (c.name == name) return &c;
  return nullptr;
}

}  // namespace forcelab
