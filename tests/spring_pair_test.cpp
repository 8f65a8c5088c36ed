// scenes/spring_pair.toml: two particles meet head-on. The overlap delta = d0 - d obeys
// m_eff delta'' = -k delta - c delta' with m_eff = M/2, so the contact lasts pi / w_d,
// w_d = w0 sqrt(1 - zeta^2), w0 = sqrt(k/m_eff), zeta = c / (2 sqrt(k m_eff)), and the relative speed comes
// back scaled by e = exp(-zeta pi / sqrt(1 - zeta^2)) (undamped: e = 1).
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "core/scene.h"
#include "helpers.h"

using namespace forcelab;

namespace {

struct Contact {
  double duration = 0.0, rebound_speed = 0.0, impact_speed = 0.0;
};

// Steps the scene and times the contact by linear interpolation of d(t) across d0 at both ends.
Contact measure_contact(const Scene& scene) {
  const Registry reg = builtin_registry();
  Simulation sim = make_simulation(scene, reg, make_particles(scene));
  const double d0 = 2.0 * param(scene.model_parameters, "particle_radius");
  auto gap = [&] {
    const auto& p = sim.particles();
    return std::abs(double(p.x[1]) - double(p.x[0])) - d0;
  };
  auto relative_speed = [&] {
    return std::abs(double(sim.particles().vx[1]) - double(sim.particles().vx[0]));
  };
  Contact c;
  c.impact_speed = relative_speed();
  double start = -1.0, end = -1.0, previous = gap();
  for (long s = 0; s < scene.steps && end < 0.0; ++s) {
    sim.step(scene.dt);
    const double g = gap();
    const double t_cross =
        sim.time() - scene.dt * g / (g - previous);  // where the line through the two crosses 0
    if (previous >= 0.0 && g < 0.0) start = t_cross;
    if (previous < 0.0 && g >= 0.0) end = t_cross;
    previous = g;
  }
  REQUIRE(start > 0.0);
  REQUIRE(end > start);
  c.duration = end - start;
  c.rebound_speed = relative_speed();
  return c;
}

}  // namespace

TEST_CASE("spring pair: contact duration and rebound speed match the linear spring-dashpot solution",
          "[spring_mass]") {
  const Registry reg = builtin_registry();
  const double c_values[] = {0.0, 0.02};  // undamped, and zeta = 0.02 / (2 sqrt(50 * 2.5e-5)) = 0.283
  for (double damping : c_values) {
    INFO("damping " << damping << " kg/s");
    const Scene scene = load_scene(test::source_path("scenes/spring_pair.toml"),
                                   {"spring_mass.damping=" + std::to_string(damping)}, reg);
    REQUIRE(scene.integrator == "leapfrog");
    const double k = param(scene.model_parameters, "stiffness");
    const double m_eff = 0.5 * param(scene.model_parameters, "particle_mass");
    const double zeta = damping / (2.0 * std::sqrt(k * m_eff));
    const double wd = std::sqrt(k / m_eff) * std::sqrt(1.0 - zeta * zeta);
    const double e = std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));

    const Contact c = measure_contact(scene);
    CHECK(c.duration == Approx(std::numbers::pi / wd).epsilon(0.01));
    CHECK(c.rebound_speed == Approx(e * c.impact_speed).epsilon(0.01));
  }
}
