// The SPH model on hand-built particle sets, against values computed by hand and, independently, in double
// straight from the equations in models/sph.h.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>

#include "baseline_sph.h"
#include "core/parameters.h"
#include "core/profile.h"
#include "core/registry.h"
#include "core/scene.h"
#include "engine/simulation.h"
#include "helpers.h"
#include "models/sph.h"

using namespace forcelab;

namespace {

const double kM = 0.00005, kH = 0.00641, kRho0 = 1000.0, kGas = 1.5, kMu = 0.1;

struct Evaluated {
  ParticleSet p;
  std::size_t density, pressure;
  std::vector<std::uint32_t> at;  // index by id
};

Evaluated evaluate(ParticleSet p, const ParamValues& values) {
  const auto model = sph_entry().make(values);
  model->attach(p);
  UniformGrid grid({-0.02f, -0.02f, -0.02f}, {0.05f, 0.05f, 0.05f}, model->interaction_radius());
  grid.build(p);
  Profile profile;
  model->compute(p, grid, profile, finish_nothing);
  const auto at = p.index_by_id();
  const std::size_t density = p.find_column("density"), pressure = p.find_column("pressure");
  return {std::move(p), density, pressure, at};
}

}  // namespace

TEST_CASE("an isolated SPH particle has the self-density M 315/(64 pi h^3)", "[sph]") {
  ParticleSet p(1);
  const auto e = evaluate(std::move(p), defaults_of(sph_entry().parameters));
  // By hand: 315/(64 pi) = 1.566681, h^3 = 2.633747e-7 m^3, so rho = 5e-5 * 5.948495e6 = 297.4247 kg/m^3,
  // p = 1.5 * (297.4247 - 1000) = -1053.863 Pa.
  CHECK(e.p.column(e.density)[0] == Approx(297.4247).epsilon(1e-6));
  CHECK(e.p.column(e.pressure)[0] == Approx(-1053.863).epsilon(1e-6));
  CHECK(e.p.ax[0] == 0.0f);
  CHECK(e.p.ay[0] == 0.0f);
  CHECK(e.p.az[0] == 0.0f);
}

TEST_CASE("SPH density, pressure and acceleration of three particles match the equations", "[sph]") {
  const std::array<std::array<double, 3>, 3> x = {{{0, 0, 0}, {0.3 * kH, 0, 0}, {0, 0.5 * kH, 0.1 * kH}}};
  const std::array<std::array<double, 3>, 3> v = {{{0, 0, 0}, {0.1, 0, 0}, {0, -0.2, 0.05}}};
  auto dist = [&](int i, int j) {
    return std::sqrt(std::pow(x[i][0] - x[j][0], 2) + std::pow(x[i][1] - x[j][1], 2) +
                     std::pow(x[i][2] - x[j][2], 2));
  };
  double rho[3], raw[3];
  for (int i = 0; i < 3; ++i) {
    double s = 0.0;
    for (int j = 0; j < 3; ++j) s += std::pow(kH * kH - dist(i, j) * dist(i, j), 3);
    rho[i] = std::max(1.0, kM * 315.0 / (64.0 * std::numbers::pi * std::pow(kH, 9)) * s);
    raw[i] = kGas * (rho[i] - kRho0);
  }
  // No floor (the default), and one between the pressures, so that it holds some of them and not others.
  const double between = 0.5 * (std::min({raw[0], raw[1], raw[2]}) + std::max({raw[0], raw[1], raw[2]}));
  for (const double floor : {-std::numeric_limits<double>::infinity(), between}) {
    INFO("pressure_floor " << floor);
    ParticleSet p(3);
    for (int i = 0; i < 3; ++i) {
      p.x[i] = float(x[i][0]), p.y[i] = float(x[i][1]), p.z[i] = float(x[i][2]);
      p.vx[i] = float(v[i][0]), p.vy[i] = float(v[i][1]), p.vz[i] = float(v[i][2]);
    }
    ParamValues values = defaults_of(sph_entry().parameters);
    values["viscosity"] = kMu;
    values["pressure_floor"] = floor;
    const auto e = evaluate(std::move(p), values);
    double pr[3];
    int held = 0;
    for (int i = 0; i < 3; ++i) pr[i] = std::max(floor, raw[i]), held += raw[i] < floor;
    if (std::isfinite(floor)) REQUIRE((held > 0 && held < 3));  // the floor holds some pressures, not all
    const double c = 45.0 / (std::numbers::pi * std::pow(kH, 6));
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t k = e.at[i];
      CHECK(e.p.column(e.density)[k] == Approx(rho[i]).epsilon(1e-5));
      CHECK(e.p.column(e.pressure)[k] == Approx(pr[i]).epsilon(1e-5));
      double a[3] = {0, 0, 0};
      for (int j = 0; j < 3; ++j) {
        if (j == i) continue;
        const double r = dist(i, j);
        for (int d = 0; d < 3; ++d)
          a[d] += kM * ((pr[i] / (rho[i] * rho[i]) + pr[j] / (rho[j] * rho[j])) * c * std::pow(kH - r, 2) *
                            (x[i][d] - x[j][d]) / r +
                        kMu * (v[j][d] - v[i][d]) / (rho[i] * rho[j]) * c * (kH - r));
      }
      const double scale = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      REQUIRE(scale > 0.0);
      // float arithmetic over a few terms: 1e-5 of the magnitude
      CHECK(std::abs(e.p.ax[k] - a[0]) < 1e-5 * scale);
      CHECK(std::abs(e.p.ay[k] - a[1]) < 1e-5 * scale);
      CHECK(std::abs(e.p.az[k] - a[2]) < 1e-5 * scale);
    }
  }
}

TEST_CASE("the seed water's lattice spacing gives the rest density inside the block", "[sph]") {
  // scenes/seed_water.toml places particles 3.6535 mm apart so a particle inside a perfect lattice has the
  // rest density; a particle two spacings from the edge already sees the whole kernel (h < 2 spacings).
  const int n = 7;
  const float s = 0.0036535f;
  ParticleSet p(n * n * n);
  for (int i = 0, k = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) p.x[k] = float(i) * s, p.y[k] = float(j) * s, p.z[k] = float(l) * s;
  const auto e = evaluate(std::move(p), defaults_of(sph_entry().parameters));
  const std::uint32_t centre = e.at[(3 * n + 3) * n + 3];
  CHECK(e.p.column(e.density)[centre] == Approx(1000.0).epsilon(1e-4));
}

TEST_CASE("SPH on a random cloud matches a brute-force double-precision evaluation of the equations",
          "[sph]") {
  // 500 particles, ~20 neighbours each within h and many candidates beyond it: catches a term that does not
  // vanish at the kernel's support, which a set with every pair inside h cannot.
  ParticleSet p = test::random_cloud(500, 0.0f, 5.0f * float(kH), 0.05f, 23);
  const ParticleSet initial = p;
  ParamValues values = defaults_of(sph_entry().parameters);
  const auto e = evaluate(std::move(p), values);
  const std::size_t n = initial.size();
  std::vector<double> rho(n), pr(n);
  auto dist = [&](std::size_t i, std::size_t j) {
    return std::sqrt(std::pow(double(initial.x[i]) - initial.x[j], 2) +
                     std::pow(double(initial.y[i]) - initial.y[j], 2) +
                     std::pow(double(initial.z[i]) - initial.z[j], 2));
  };
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (std::size_t j = 0; j < n; ++j)
      if (dist(i, j) < kH) s += std::pow(kH * kH - dist(i, j) * dist(i, j), 3);
    rho[i] = std::max(1.0, kM * 315.0 / (64.0 * std::numbers::pi * std::pow(kH, 9)) * s);
    pr[i] = kGas * (rho[i] - kRho0);
  }
  const double c = 45.0 / (std::numbers::pi * std::pow(kH, 6));
  const float* vel[3] = {initial.vx.data(), initial.vy.data(), initial.vz.data()};
  const float* pos[3] = {initial.x.data(), initial.y.data(), initial.z.data()};
  const float* out[3] = {e.p.ax.data(), e.p.ay.data(), e.p.az.data()};
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double a[3] = {0, 0, 0};
    for (std::size_t j = 0; j < n; ++j) {
      const double r = dist(i, j);
      if (j == i || r >= kH) continue;
      for (int d = 0; d < 3; ++d)
        a[d] += kM * ((pr[i] / (rho[i] * rho[i]) + pr[j] / (rho[j] * rho[j])) * c * std::pow(kH - r, 2) *
                          (double(pos[d][i]) - pos[d][j]) / r +
                      kMu * (double(vel[d][j]) - vel[d][i]) / (rho[i] * rho[j]) * c * (kH - r));
    }
    for (int d = 0; d < 3; ++d) {
      scale = std::max(scale, std::abs(a[d]));
      worst = std::max(worst, std::abs(out[d][e.at[i]] - a[d]));
    }
  }
  // float sums of ~20 terms: measured 5.5e-7 of the largest acceleration; 1e-5 leaves room and still
  // catches a missing or extra pair (each is ~1e-2 of it).
  CHECK(worst < 1e-5 * scale);
}

TEST_CASE("the benchmarks' straightforward baseline computes the same SPH accelerations", "[sph][bench]") {
  // bench/ measures every optimisation against it, so it must do the same work: compiled for the chosen
  // SIMD target and compiled portably.
  const auto portable = GENERATE(bench::BaselineSph::Portable::kNo, bench::BaselineSph::Portable::kYes);
  const ParticleSet cloud = test::random_cloud(500, 0.0f, 5.0f * float(kH), 0.05f, 29);
  const ParamValues values = defaults_of(sph_entry().parameters);
  const auto fast = evaluate(cloud, values);
  const Registry reg = builtin_registry();
  External box;
  box.box_max = {5.0f * float(kH), 5.0f * float(kH), 5.0f * float(kH)};
  Simulation slow(cloud, std::make_unique<bench::BaselineSph>(values, box.box_min, box.box_max, portable),
                  reg.find_integrator("leapfrog")->make({}), box);
  slow.evaluate();
  const auto at = slow.particles().index_by_id();
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float a = fast.p.ax[fast.at[i]], b = slow.particles().ax[at[i]];
    scale = std::max(scale, double(std::abs(a)));
    worst = std::max(worst, double(std::abs(a - b)));
  }
  CHECK(worst < 1e-5 * scale);  // two float summation orders: rounding only (see the test above)
}

TEST_CASE("walls.particles: the walls fill the density their half space takes from the particles beside them",
          "[sph][walls]") {
  // A block of the seed's water filling a box's floor, no gravity: the bottom layer sits s/2 from the floor,
  // where the half space beyond it holds kernels::wall_density_share(s / (2 h)) = 18% of the kernel.
  const Registry reg = builtin_registry();
  const std::string scene = R"(
[simulation]
model = "sph"
dt = 0.0005
[domain]
min = [0, 0, 0]
max = [0.036535, 0.036535, 0.1]
gravity = [0, 0, 0]
[[block]]
min = [0, 0, 0]
count = [10, 10, 10]
spacing = 0.0036535
)";
  auto layers = [&](bool particles) {
    const Scene s =
        parse_scene(scene, "walls", {particles ? "walls.particles=true" : "walls.particles=false"}, reg);
    Simulation sim = make_simulation(s, reg, make_particles(s));
    sim.evaluate();
    const ParticleSet& p = sim.particles();
    const auto& rho = p.column(p.find_column("density"));
    // The bottom layer's middle (more than h from the side walls) and the block's centre.
    double bottom = 0.0, centre = 0.0;
    int nb = 0, nc = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const bool middle = std::abs(p.x[i] - 0.0182675f) < 0.004f && std::abs(p.y[i] - 0.0182675f) < 0.004f;
      if (middle && p.z[i] < 0.003f) bottom += rho[i], ++nb;
      if (middle && std::abs(p.z[i] - 0.0182675f) < 0.003f) centre += rho[i], ++nc;
    }
    REQUIRE(nb > 0);
    REQUIRE(nc > 0);
    return std::array<double, 2>{bottom / nb, centre / nc};
  };
  const auto penalty = layers(false), walls = layers(true);
  CHECK(penalty[1] == Approx(walls[1]).epsilon(1e-6));  // the centre is more than h from every wall
  // Measured: the bottom layer at 0.857 of the centre's density without the walls' share, 1.042 with it
  // (the continuum's 18% exceeds the lattice's own deficit, 14%, at h = 1.75 spacings). The same bits on
  // every target, so the bounds separate the two with room: starved below 0.9, filled within 6%.
  CHECK(penalty[0] < 0.9 * penalty[1]);
  CHECK(std::abs(walls[0] / walls[1] - 1.0) < 0.06);
  const auto r = test::run_forcelab("run " + test::temp_file("walls.toml", scene) +
                                    " --model spring_mass --set walls.particles=true --steps 1");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("walls.particles") != std::string::npos);
}
