// Each integrator's observed convergence order on the harmonic oscillator x'' = -w^2 x, exact solution
// x = cos(w t), v = -w sin(w t), run through Simulation so the step logic (when to evaluate) is tested too.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "core/registry.h"
#include "engine/simulation.h"

using namespace forcelab;

namespace {

// A force model with no neighbours: a = -w^2 x on every axis.
class Harmonic final : public ForceModel {
 public:
  std::string_view name() const override { return "harmonic"; }
  double particle_mass() const override { return 1.0; }
  float interaction_radius() const override { return 0.0f; }
  void compute(ParticleSet& p, const UniformGrid&, Profile&, const Finish& finish) override {
    for (std::size_t i = 0; i < p.size(); ++i) p.ax[i] = -p.x[i], p.ay[i] = -p.y[i], p.az[i] = -p.z[i];
    finish(0, std::uint32_t(p.size()));
  }
  double stable_dt(const StateBounds&) const override { return 2.0; }
};

// Global error |(x, v) - exact| at t = T (w = 1) after T/dt steps.
double error_at(const IntegratorEntry& integrator, int steps, double t_end) {
  ParticleSet p(1);
  p.x[0] = 1.0f;
  Simulation sim(std::move(p), std::make_unique<Harmonic>(), integrator.make({}), External{});
  const double dt = t_end / steps;
  for (int s = 0; s < steps; ++s) sim.step(dt);
  const double ex = sim.particles().x[0] - std::cos(t_end), ev = sim.particles().vx[0] + std::sin(t_end);
  return std::sqrt(ex * ex + ev * ev);
}

}  // namespace

TEST_CASE("integrators converge at their formal order", "[integrators]") {
  struct Expect {
    const char* name;
    double order;
    int coarsest;  // steps over T = 2; float round-off (~1e-7 per step) must stay well below the finest error
  };
  const Expect expected[] = {
      {"explicit_euler", 1, 100}, {"symplectic_euler", 1, 100}, {"leapfrog", 2, 25}, {"rk4", 4, 5}};
  const Registry reg = builtin_registry();
  REQUIRE(reg.integrators().size() == std::size(expected));  // a new integrator needs its expected order here
  for (const auto& e : expected) {
    INFO("integrator " << e.name);
    const IntegratorEntry* integrator = reg.find_integrator(e.name);
    REQUIRE(integrator);
    // Least-squares slope of log(error) against log(dt) over four halvings of dt.
    std::vector<double> lx, ly;
    for (int k = 0; k < 4; ++k) {
      const int steps = e.coarsest << k;
      lx.push_back(std::log(2.0 / steps));
      ly.push_back(std::log(error_at(*integrator, steps, 2.0)));
    }
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < lx.size(); ++k) mx += lx[k] / 4, my += ly[k] / 4;
    double sxy = 0, sxx = 0;
    for (std::size_t k = 0; k < lx.size(); ++k)
      sxy += (lx[k] - mx) * (ly[k] - my), sxx += (lx[k] - mx) * (lx[k] - mx);
    const double order = sxy / sxx;
    CHECK(order == Approx(e.order).margin(0.2));
  }
}
