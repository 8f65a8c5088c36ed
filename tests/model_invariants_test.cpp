// Invariants that every registered model must keep; a newly registered model is checked here without a new
// test. Each model sees a random cloud a few interaction radii wide, with velocities, no gravity, no walls.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>

#include <omp.h>
#include <catch2/catch.hpp>

#include "core/registry.h"
#include "core/simulation.h"
#include "helpers.h"

using namespace forcelab;

namespace {

// ~500 particles in a cube 5 radii wide: about 20 neighbours each within the radius.
ParticleSet cloud_for(const ModelEntry& entry, std::uint32_t seed) {
  const auto m = entry.make(defaults_of(entry.parameters));
  const float r = m->interaction_radius();
  return test::random_cloud(500, 0.0f, 5.0f * r, 0.05f, seed);
}

External no_external(const ForceModel& m) {
  External e;
  e.box_min = {0.0f, 0.0f, 0.0f};
  const float w = 5.0f * m.interaction_radius();
  e.box_max = {w, w, w};
  return e;
}

Simulation simulation(const ModelEntry& entry, ParticleSet p, const char* integrator = "leapfrog") {
  static const Registry reg = builtin_registry();
  auto model = entry.make(defaults_of(entry.parameters));
  const External e = no_external(*model);
  return Simulation(std::move(p), std::move(model), reg.find_integrator(integrator)->make({}), e);
}

std::vector<float> by_id(const ParticleSet& p, const std::vector<float>& column) {
  std::vector<float> out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[p.id[i]] = column[i];
  return out;
}

}  // namespace

TEST_CASE("every model's internal forces sum to zero", "[models][invariants]") {
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models()) {
    INFO("model " << entry.name);
    Simulation sim = simulation(entry, cloud_for(entry, 7));
    sim.evaluate();
    const auto& p = sim.particles();
    const double m = sim.model().particle_mass();
    double sum[3] = {0, 0, 0}, magnitude = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      sum[0] += m * p.ax[i], sum[1] += m * p.ay[i], sum[2] += m * p.az[i];
      magnitude +=
          m * std::sqrt(double(p.ax[i]) * p.ax[i] + double(p.ay[i]) * p.ay[i] + double(p.az[i]) * p.az[i]);
    }
    REQUIRE(magnitude > 0.0);  // the cloud is dense enough to interact
    // Each pair term is computed twice, exactly negated; only the float rounding of each particle's sum of
    // ~20 terms (at most ~20 * 6e-8 = 1.2e-6 of the terms' magnitudes) is left. Measured: ~5e-9 of sum |M a|
    // for both models; the bound 1e-6 sits between, so a one-sided term (a pair counted once) fails it.
    for (double s : sum) CHECK(std::abs(s) < 1e-6 * magnitude);
  }
}

TEST_CASE("every model's results follow the particles when they are permuted in memory",
          "[models][invariants]") {
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models()) {
    INFO("model " << entry.name);
    ParticleSet original = cloud_for(entry, 11);
    ParticleSet shuffled = original;
    std::vector<std::uint32_t> order(original.size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), std::mt19937(12));
    shuffled.reorder(order);  // ids travel with their particles

    Simulation a = simulation(entry, std::move(original)), b = simulation(entry, std::move(shuffled));
    for (int s = 0; s < 5; ++s) a.step(1e-5), b.step(1e-5);
    a.evaluate(), b.evaluate();
    // The grid orders particles by (cell, id) whatever order they came in, so every sum is taken in the same
    // order: equal, not merely close.
    const auto& pa = a.particles();
    const auto& pb = b.particles();
    for (auto col : {&ParticleSet::x, &ParticleSet::vx, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
      CHECK(by_id(pa, pa.*col) == by_id(pb, pb.*col));
  }
}

TEST_CASE("every model and integrator gives bitwise identical results for 1, 2 and 3 threads",
          "[models][invariants]") {
  // Three threads split the pair loops' layers unevenly (LayerSchedule::for_each_cell_in_layers).
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models())
    for (const auto& integrator : reg.integrators()) {
      INFO("model " << entry.name << ", integrator " << integrator.name);
      std::vector<ParticleSet> results;
      for (int threads : {1, 2, 3}) {
        omp_set_num_threads(threads);
        Simulation sim = simulation(entry, cloud_for(entry, 13), integrator.name.c_str());
        for (int s = 0; s < 5; ++s) sim.step(1e-5);
        sim.evaluate();
        results.push_back(sim.particles());
      }
      omp_set_num_threads(2);
      const auto& p1 = results[0];
      for (std::size_t r = 1; r < results.size(); ++r) {
        const auto& pr = results[r];
        CHECK(p1.id == pr.id);
        for (auto col :
             {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
              &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
          CHECK(std::memcmp((p1.*col).data(), (pr.*col).data(), p1.size() * sizeof(float)) == 0);
      }
    }
}

TEST_CASE("every model reports a positive, finite stable time step", "[models][invariants]") {
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models()) {
    INFO("model " << entry.name);
    Simulation sim = simulation(entry, cloud_for(entry, 17));
    sim.evaluate();
    const double dt = sim.model().max_stable_dt(sim.particles());
    CHECK(dt > 0.0);
    CHECK(std::isfinite(dt));
  }
}

TEST_CASE("every model gives the same accelerations on a reused (Verlet skin) grid as on a fresh one",
          "[models][invariants]") {
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models()) {
    INFO("model " << entry.name);
    auto probe = entry.make(defaults_of(entry.parameters));
    const ParticleSet cloud = cloud_for(entry, 19);
    Simulation fresh(cloud, entry.make(defaults_of(entry.parameters)),
                     reg.find_integrator("leapfrog")->make({}), no_external(*probe), 0.0f);
    Simulation reused(cloud, entry.make(defaults_of(entry.parameters)),
                      reg.find_integrator("leapfrog")->make({}), no_external(*probe), 0.5f);
    // Steps small enough that no particle leaves the skin (the random cloud's accelerations reach ~1e5
    // m/s^2): the second grid is built once and reused.
    for (int s = 0; s < 4; ++s) fresh.step(1e-7), reused.step(1e-7);
    fresh.evaluate(), reused.evaluate();
    CHECK(reused.grid().builds() == 1);
    const auto& pf = fresh.particles();
    const auto& pr = reused.particles();
    const auto fx = by_id(pf, pf.ax), rx = by_id(pr, pr.ax), fz = by_id(pf, pf.az), rz = by_id(pr, pr.az);
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < fx.size(); ++i) {
      scale = std::max(scale, double(std::abs(fx[i])));
      diff = std::max({diff, double(std::abs(fx[i] - rx[i])), double(std::abs(fz[i] - rz[i]))});
    }
    // The same pairs summed in another order (the cells differ): float rounding only.
    CHECK(diff < 1e-5 * scale);
  }
}

TEST_CASE("every model finishes each particle once, with its final acceleration, and reads no velocity after",
          "[models][invariants]") {
  // Finishing a particle poisons its velocity, as an integrator's update there would change it: a pass that
  // read the velocity of a finished particle would give another acceleration. Three evaluations on the same
  // cells take spring_mass through its three sources of candidates (grid ranges, ranges and listing, list).
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models())
    for (int threads : {1, 2, 3}) {
      INFO("model " << entry.name << ", " << threads << " threads");
      omp_set_num_threads(threads);
      auto model = entry.make(defaults_of(entry.parameters)),
           plain = entry.make(defaults_of(entry.parameters));
      ParticleSet p = cloud_for(entry, 23);
      model->attach(p), plain->attach(p);
      const External box = no_external(*model);
      UniformGrid grid(box.box_min, box.box_max, model->interaction_radius(), 0.0f, model->grid_split_x());
      grid.build(p);
      Profile profile;
      for (int evaluation = 0; evaluation < 3; ++evaluation) {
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
        int once = 0, final = 0, same = 0;
        for (std::size_t i = 0; i < q.size(); ++i) {
          once += calls[i] == 1;
          final += std::memcmp(&seen[i], &q.ax[i], sizeof(float)) == 0;
          same += q.ax[i] == expected.ax[i] && q.ay[i] == expected.ay[i] && q.az[i] == expected.az[i];
        }
        CHECK(once == int(q.size()));
        CHECK(final == int(q.size()));
        CHECK(same == int(q.size()));
      }
    }
  omp_set_num_threads(2);
}

TEST_CASE("every model and integrator: the guard's scan is that of the new state", "[models][invariants]") {
  // leapfrog's guard scans each particle as the evaluation finishes it (Integrator::ends_with_then), the
  // others scan after the step: either way the guard's extremes are those of a fresh scan of the state the
  // step left (the maxima are exact, so equal, not close). At dt = 1e-6 s the closing kick changes the
  // cloud's speeds (0.05 m/s) by about 5% (accelerations to ~1e5 m/s^2), so a scan before it would differ.
  const Registry reg = builtin_registry();
  for (const auto& entry : reg.models())
    for (const auto& integrator : reg.integrators())
      for (int threads : {1, 2, 3}) {
        INFO("model " << entry.name << ", integrator " << integrator.name << ", " << threads << " threads");
        omp_set_num_threads(threads);
        Simulation sim = simulation(entry, cloud_for(entry, 29), integrator.name.c_str());
        for (int s = 0; s < 3; ++s) {
          sim.step(1e-6);
          const StateScan fresh = scan_state(sim.particles(), sim.model().stable_dt_needs_acceleration());
          CHECK(fresh.bounds.max_speed > 0.0);
          CHECK(sim.last_bounds().max_speed == fresh.bounds.max_speed);
          CHECK(sim.last_bounds().max_acceleration == fresh.bounds.max_acceleration);
        }
      }
  omp_set_num_threads(2);
}
