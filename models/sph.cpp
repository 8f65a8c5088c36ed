// sph (models/sph.h): its two passes as pair kernels of the engine, and the model.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/model.h"  // compiles this file once per SIMD target
#include "engine/sample.h"
#include "models/sph.h"
#include "models/sph_kernels.h"

FORCELAB_MODEL_BEGIN(sph)

// What the two passes read and write.
struct SphPassData {
  const float *x, *y, *z, *vx, *vy, *vz;
  float *density, *pressure, *ax, *ay, *az;
  float *pressure_term, *inv_density;  // pass 1 for pass 2: p_i/rho_i^2 M 45/(pi h^6), 1/rho_i
  const float* weight;                 // with a mass per kind: each particle's mass over M; else null
  std::size_t n;
  float h, density_scale, pressure_scale, rest_pressure, pressure_floor, gas_stiffness, rest_density,
      viscosity_scale;  // M 45/(pi h^6) times the viscosity mu
  // The domain box's walls as boundary particles (walls.particles): their density and pressure terms.
  bool wall_particles;
  bool walls[3];  // the axes whose faces have walls
  float box_min[3], box_max[3];
};

// Pass 1: the poly6 factor (h^2 - r^2)^3 of every pair, on both particles. Per pair: 3 subtractions and 5
// multiplications on the positions. kWeighted (a boundary mass other than M): each particle's share
// weighed by the other's mass over M, its one input.
template <bool kWeighted>
struct DensityKernel {
  static constexpr int kInputs = kWeighted ? 1 : 0, kOutputs = 1, kWeight = kWeighted ? 0 : -1;
  static constexpr std::array<int, kOutputs> kShare = {Share::kSymmetric};
  static constexpr bool kZeroBeyondCutoff = true;
  float cutoff2;  // h^2
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V d = Max(cutoff2 - p.r2, 0.0f);
    out[0] = d * d * d;
  }
};

// Pass 2: pressure and viscosity, equal and opposite. Inputs: c p/rho^2 (c = M 45/(pi h^6)), and with
// viscosity 1/rho and the velocity; kWeighted, last, the mass over M that weighs the other's share. Per
// pair: one sqrt, one division, ~30 flops. r is floored at 1e-6 h.
template <bool kViscous, bool kWeighted>
struct ForceKernel {
  static constexpr int kInputs = (kViscous ? 5 : 1) + (kWeighted ? 1 : 0), kOutputs = 3,
                       kWeight = kWeighted ? kInputs - 1 : -1;
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kOpposite, Share::kOpposite};
  static constexpr bool kZeroBeyondCutoff = true;
  // The inputs, in the order the pass hands them.
  enum Input : int { kPressureTerm, kInvDensity, kVx, kVy, kVz };
  float cutoff2, h, r2_floor;
  float viscosity_scale;  // c mu: the viscosity times M 45/(pi h^6)
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V rr = Sqrt(Max(p.r2, r2_floor));
    // (h - r): squared the spiky gradient's factor, alone the viscosity kernel's
    const V fall = Max(h - rr, 0.0f);
    const V s = (p.i[kPressureTerm] + p.j[kPressureTerm]) * (fall * fall) / rr;
    out[0] = -s * p.dx, out[1] = -s * p.dy, out[2] = -s * p.dz;  // along x_i - x_j
    if constexpr (kViscous) {
      const V w = viscosity_scale * p.i[kInvDensity] * fall * p.j[kInvDensity];  // c mu (h - r)/(rho_i rho_j)
      for (int a = 0; a < 3; ++a) out[a] = MulAdd(w, p.j[kVx + a] - p.i[kVx + a], out[a]);  // v_j - v_i
    }
  }
};

// The walls' share of particle i: calls f(t, axis, sign) for each face of the box within h of it, t its
// distance over h (0 past the face), sign +1 where the fluid lies above the face along the axis.
template <class F>
void for_each_near_face(const SphPassData& d, std::uint32_t i, F&& f) {
  const float x[3] = {d.x[i], d.y[i], d.z[i]};
  for (int k = 0; k < 3; ++k) {
    if (!d.walls[k]) continue;
    const float below = (x[k] - d.box_min[k]) / d.h, above = (d.box_max[k] - x[k]) / d.h;
    if (below < 1.0f) f(std::max(below, 0.0f), k, 1.0f);
    if (above < 1.0f) f(std::max(above, 0.0f), k, -1.0f);
  }
}

// A particle's pressure from its density: the equation of state, at least pressure_floor.
template <class T>
T pressure_of(const SphPassData& d, T rho) {
  return std::max(T(d.pressure_floor), T(d.rest_pressure) + T(d.gas_stiffness) * (rho - T(d.rest_density)));
}

// Pass 1, then each particle's density (its own term added, and the walls' with walls.particles),
// pressure, and pass 2's inputs, as soon as its sum is final.
void density_pass(const UniformGrid& grid, LayerSchedule& schedule, const SphPassData& d) {
  const float h2 = d.h * d.h;
  engine::with_flags(
      [&]<bool kWeighted>() {
        auto finish = [&](std::uint32_t begin, std::uint32_t end) {
          for (std::uint32_t i = begin; i < end; ++i) {
            float wall = 0.0f;
            if (d.wall_particles)
              for_each_near_face(d, i, [&](float t, int, float) { wall += kernels::wall_density_share(t); });
            float own = h2 * h2 * h2;  // its own term, at r = 0
            if constexpr (kWeighted) own *= d.weight[i];
            const float rho = std::max(1.0f, d.density_scale * (d.density[i] + own) + d.rest_density * wall);
            const float pi = pressure_of(d, rho);
            d.density[i] = rho;
            d.pressure[i] = pi;
            d.pressure_term[i] = d.pressure_scale * pi / (rho * rho);
            d.inv_density[i] = 1.0f / rho;
          }
        };
        using K = DensityKernel<kWeighted>;
        std::array<const float*, K::kInputs> in{};
        if constexpr (kWeighted) in = {d.weight};
        engine::block_pass(grid, schedule, K{h2}, PassColumns<K::kInputs, 1>{d.x, d.y, d.z, in, {d.density}},
                           d.n, PassPhases{.when_final = finish});
      },
      d.weight != nullptr);
}

// Pass 2's inputs in ForceKernel's order, of floats or of doubles (the reference).
template <bool kViscous, bool kWeighted, class T>
std::array<const T*, ForceKernel<kViscous, kWeighted>::kInputs> force_inputs(const T* term, const T* inv,
                                                                             const T* vx, const T* vy,
                                                                             const T* vz, const T* weight) {
  if constexpr (kViscous && kWeighted)
    return {term, inv, vx, vy, vz, weight};
  else if constexpr (kViscous)
    return {term, inv, vx, vy, vz};
  else if constexpr (kWeighted)
    return {term, weight};
  else
    return {term};
}

void force_pass(const UniformGrid& grid, LayerSchedule& schedule, const SphPassData& d, const Finish& outer) {
  const float h = d.h, floor = (1e-6f * h) * (1e-6f * h);
  const std::array<float*, 3> a = {d.ax, d.ay, d.az};
  // With walls.particles, the walls' pressure on each particle before it is finished.
  const Finish with_walls = [&](std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float s = 2.0f * d.pressure[i] / (d.density[i] * d.density[i]) * d.rest_density;
      for_each_near_face(
          d, i, [&](float t, int k, float sign) { a[k][i] += sign * s * kernels::wall_gradient(t, h); });
    }
    outer(begin, end);
  };
  const Finish& finish = d.wall_particles ? with_walls : outer;
  // Viscosity 0 and a mass per kind are other instantiations of the kernel, chosen once per evaluation.
  engine::with_flags(
      [&]<bool kViscous, bool kWeighted>() {
        using K = ForceKernel<kViscous, kWeighted>;
        engine::block_pass(
            grid, schedule, K{h * h, h, floor, d.viscosity_scale},
            PassColumns<K::kInputs, 3>{
                d.x, d.y, d.z,
                force_inputs<kViscous, kWeighted>(d.pressure_term, d.inv_density, d.vx, d.vy, d.vz, d.weight),
                a},
            d.n, PassPhases{.after_pass = &finish});
      },
      d.viscosity_scale > 0.0f, d.weight != nullptr);
}

// Both passes' kernels over every pair in double precision, with each particle's density, pressure and
// pass 2's inputs in double between them (d: the passes' constants, Sph::constants; weight: each
// particle's mass over M, or empty for one mass).
void reference(const SphPassData& d, ReferenceState& s, const Periodic& w,
               const std::vector<double>& weight) {
  const std::size_t n = s.x.size();
  std::vector<double> sum(n), term(n), inv(n);
  const double h2 = double(d.h) * d.h;
  const bool weighted = !weight.empty();
  if (weighted)
    engine::reference_pass(
        DensityKernel<true>{d.h * d.h},
        ReferenceColumns<1, 1>{s.x.data(), s.y.data(), s.z.data(), {weight.data()}, {sum.data()}}, n, w);
  else
    engine::reference_pass(DensityKernel<false>{d.h * d.h},
                           ReferenceColumns<0, 1>{s.x.data(), s.y.data(), s.z.data(), {}, {sum.data()}}, n,
                           w);
  for (std::size_t i = 0; i < n; ++i) {
    const double own = weighted ? weight[i] * h2 * h2 * h2 : h2 * h2 * h2;
    const double rho = std::max(1.0, double(d.density_scale) * (sum[i] + own));
    const double p = pressure_of(d, rho);
    term[i] = double(d.pressure_scale) * p / (rho * rho), inv[i] = 1.0 / rho;
  }
  const float h = d.h, floor = (1e-6f * h) * (1e-6f * h);
  const std::array<double*, 3> a = {s.ax.data(), s.ay.data(), s.az.data()};
  engine::with_flags(
      [&]<bool kViscous, bool kWeighted>() {
        using K = ForceKernel<kViscous, kWeighted>;
        engine::reference_pass(K{h * h, h, floor, d.viscosity_scale},
                               ReferenceColumns<K::kInputs, 3>{
                                   s.x.data(), s.y.data(), s.z.data(),
                                   force_inputs<kViscous, kWeighted>(term.data(), inv.data(), s.vx.data(),
                                                                     s.vy.data(), s.vz.data(), weight.data()),
                                   a},
                               n, w);
      },
      d.viscosity_scale > 0.0f, weighted);
}

class Sph final : public ForceModel {
 public:
  static constexpr std::string_view
      kName = "sph",
      kDescription = "two-pass SPH water: density and pressure, then pressure and viscosity (Algorithm 12)";
  static std::vector<ParamSpec> parameters() {
    return {
        {"particle_mass", 0.00005, "kg", 0.0, kInf, true, "mass M of every particle (Table 6.2)"},
        {"rest_density", 1000.0, "kg/m^3", 0.0, kInf, true, "rest density rho_rest (Table 6.2)"},
        {"rest_pressure", 0.0, "Pa", -kInf, kInf, false, "pressure p_rest at rest density (Table 6.2)"},
        {"gas_stiffness", 1.5, "m^2/s^2", 0.0, kInf, false,
         "k_gas in p = p_rest + k_gas (rho - rho_rest); sound speed sqrt(k_gas) (Table 6.2)"},
        {"pressure_floor", -kInf, "Pa", -kInf, kInf, false,
         "least pressure: 0 stops pressure pulling particles together (tensile instability); default none"},
        {"kernel_length", 0.00641, "m", 0.0, kInf, true, "smoothing kernel support h (Table 6.2)"},
        {"viscosity", 0.1, "Pa s", 0.0, kInf, false,
         "dynamic viscosity mu (not in Table 6.2; see README for the choice); 0 skips the viscosity term"},
    };
  }

  static ModelTesting testing() {
    ModelTesting t;
    // 512 particles of the seed's water (Table 6.2) at its rest spacing, in zero gravity with no walls.
    t.scene = R"(
  [simulation]
  dt = 0.0005
  steps = 100
  [domain]
  min = [-0.05, -0.05, -0.05]
  max = [0.05, 0.05, 0.05]
  gravity = [0, 0, 0]
  [walls]
  enabled = false
  [[block]]
  min = [-0.014614, -0.014614, -0.014614]
  count = [8, 8, 8]
  spacing = 0.0036535
  )";
    t.stiffness = "gas_stiffness";
    t.stability_stiffnesses = {1.5, 6.0, 24.0, 96.0, 384.0};
    t.lengths = {"kernel_length"};
    // The resting block for 0.2 s; the prediction is the CFL step at rest, 0.15 h / sqrt(k_gas).
    t.stability_scene = "resting_block";
    // The resting block barely moves while stable: its runs below the critical step stay within 1.9 times
    // the reference's largest kinetic energy (every stiffness and integrator, measured), while above it, at
    // k_gas 96 and 384, a run blows apart early and coasts at 28 to 100 times it, which the default bound
    // of 100 let through.
    t.stability_escape_bound = 3.0;
    // 0.2 s: just above their limit the symplectic schemes' energy grows slowly, and shorter runs move the
    // limit up (leapfrog at k_gas 96: 1.15e-4 s over 0.2 s, 1.40e-4 over 0.05 s, 2.15e-4 over 0.025 s,
    // measured). Explicit Euler's energy grows at every dt, so its limit is where the growth passes the
    // bound within the run, inversely as long as the run: it runs 255 CFL steps (0.2 s at the seed's k_gas
    // 1.5, a sixteenth of that at 384), or its runs at the stiffest would take 300,000 steps each.
    auto cfl = [](const ParamValues& v) {
      return 0.15 * param(v, "kernel_length") / std::sqrt(param(v, "gas_stiffness"));
    };
    t.stability_duration = [cfl](const ParamValues& v, const std::string& integrator) {
      return integrator == "explicit_euler" ? 255.0 * cfl(v) : 0.2;
    };
    t.theory = [cfl](const ParamValues& v, const std::string&, double) -> StabilityTheory {
      return {cfl(v), "CFL 0.15 h / c"};
    };
    t.skips = {"sph.viscosity=0", "walls.enabled=false", "domain.gravity=[0,0,0]", "grid.skin=0.1"};
    return t;
  }

  explicit Sph(const ParamValues& v)
      : mass_(float(param(v, "particle_mass"))),
        rest_density_(float(param(v, "rest_density"))),
        rest_pressure_(float(param(v, "rest_pressure"))),
        pressure_floor_(float(param(v, "pressure_floor"))),
        gas_stiffness_(float(param(v, "gas_stiffness"))),
        h_(float(param(v, "kernel_length"))),
        viscosity_(float(param(v, "viscosity"))) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return h_; }
  int grid_split_x() const override { return 3; }  // rows of 2.33 h: measured faster than 1, 2 or 4
  // Boundary particles count in the density and push with their pressure like fluid, and do not move (the
  // dynamic boundary of Crespo et al. 2007, as DualSPHysics has it). They hold stiff water only with
  // pressure_floor = 0 (docs/validation.md).
  bool supports(Kind) const override { return true; }
  // walls.particles: the box's walls count in density and pressure (sph.h's "Walls"); kinds.boundary_mass:
  // each particle's share of a pair weighed by the other's mass over M (the sums' m_j) where it is not M.
  void attach_walls(const External& e) override {
    wall_particles_ = e.wall_particles;
    box_min_ = e.box_min, box_max_ = e.box_max, walls_ = e.walls;
    boundary_weight_ = e.boundary_mass > 0.0 ? float(e.boundary_mass / mass_) : 1.0f;
  }

  void attach(ParticleSet& p) override {
    density_ = p.add_column("density", true);
    pressure_ = p.add_column("pressure", true);
  }

  // The passes' constants (their columns unset).
  SphPassData constants() const {
    SphPassData d{};
    d.h = h_;
    d.density_scale = float(mass_ * kernels::poly6_coefficient(h_));
    d.pressure_scale = float(mass_ * kernels::spiky_gradient_coefficient(h_));
    d.rest_pressure = rest_pressure_, d.pressure_floor = pressure_floor_, d.gas_stiffness = gas_stiffness_,
    d.rest_density = rest_density_;
    d.viscosity_scale = float(mass_ * kernels::viscosity_laplacian_coefficient(h_)) * viscosity_;
    return d;
  }

  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override {
    const std::size_t n = p.size();
    pressure_term_.resize(n + ParticleSet::kSlack);
    inv_density_.resize(n + ParticleSet::kSlack);
    SphPassData d = constants();
    d.x = p.x.data(), d.y = p.y.data(), d.z = p.z.data(), d.vx = p.vx.data(), d.vy = p.vy.data(),
    d.vz = p.vz.data();
    d.density = p.column(density_).data(), d.pressure = p.column(pressure_).data();
    d.ax = p.ax.data(), d.ay = p.ay.data(), d.az = p.az.data();
    d.pressure_term = pressure_term_.data(), d.inv_density = inv_density_.data(), d.n = n;
    if (const std::size_t kinds = p.kinds(); kinds != ParticleSet::npos && boundary_weight_ != 1.0f) {
      weight_.resize(n + ParticleSet::kSlack);
      const float* kind = p.column(kinds).data();
      for_each_chunk(n, [&](std::size_t b, std::size_t m) {
        for (std::size_t i = b; i < b + m; ++i)
          weight_[i] = kind[i] == float(std::uint8_t(Kind::kFluid)) ? 1.0f : boundary_weight_;
      });
      d.weight = weight_.data();
    }
    d.wall_particles = wall_particles_;
    for (int k = 0; k < 3; ++k)
      d.box_min[k] = box_min_[k], d.box_max[k] = box_max_[k], d.walls[k] = walls_[k];
    {
      ScopedTimer t(profile, "sph.density");
      density_pass(grid, schedule_, d);
    }
    ScopedTimer t(profile, "sph.force");
    force_pass(grid, schedule_, d, finish);
  }

  // The fields at x from the fluid particles with the density pass's kernel, poly6: V_j W = M K (h^2 -
  // r^2)^3 / rho_j, K = 315 / (64 pi h^9).
  std::optional<FieldSample> sample(const ParticleSet& p, const UniformGrid& grid,
                                    const Vec3f& x) const override {
    const float h2 = h_ * h_;
    const double scale = mass_ * kernels::poly6_coefficient(h_);
    const auto rho = p.column(density_);
    return shepard_sample(p, grid, x, h2, rho, p.column(pressure_), [&](std::uint32_t j, float r2) {
      const double d = double(h2) - double(r2);
      return scale * d * d * d / rho[j];
    });
  }

  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p,
                                                             const UniformGrid& grid) const override {
    ReferenceState s(p);
    std::vector<double> weight;
    if (p.kinds() != ParticleSet::npos && boundary_weight_ != 1.0f)
      for (std::size_t i = 0; i < p.size(); ++i)
        weight.push_back(p.kind(i) == Kind::kFluid ? 1.0 : boundary_weight_);
    reference(constants(), s, grid.periodic(), weight);
    return s.accelerations();
  }

  // Three explicit limits, the smallest wins: Monaghan's (1994), dt = 0.3 min(h_M / (c + |v|max),
  // sqrt(h_M / |a|max)), where h_M is his smoothing length, half the support radius of his cubic spline,
  // while this model's h (Mueller et al. 2003) is the support radius itself: h_M = h / 2. So
  //   CFL       0.15 h / (c + |v|max),  c = sqrt(dp/drho) = sqrt(k_gas)
  //   force     0.3 sqrt(h / (2 |a|max))
  //   viscous   0.125 h^2 rho_rest / mu
  // The stability map measures leapfrog's and symplectic Euler's critical dt at 1.2 to 3.2 times this on the
  // resting block, k_gas 1.5 to 384 m^2/s^2 (0.4 h / c, the coefficient used before with the support radius,
  // sat at up to 2.2 times their critical dt).
  double stable_dt(const StateBounds& b) const override {
    const double h = h_;
    double dt = 0.15 * h / (std::sqrt(double(gas_stiffness_)) + b.max_speed);
    if (b.max_acceleration > 0.0) dt = std::min(dt, 0.3 * std::sqrt(0.5 * h / b.max_acceleration));
    if (viscosity_ > 0.0f) dt = std::min(dt, 0.125 * h * h * rest_density_ / viscosity_);
    return dt;
  }

 private:
  float mass_, rest_density_, rest_pressure_, pressure_floor_, gas_stiffness_, h_, viscosity_;
  std::size_t density_ = ParticleSet::npos, pressure_ = ParticleSet::npos;
  bool wall_particles_ = false;
  Vec3f box_min_{}, box_max_{};
  std::array<bool, 3> walls_{};
  float boundary_weight_ = 1.0f;  // a boundary particle's mass over M
  Column weight_;                 // each particle's mass over M, where a boundary's is not M
  // Written by pass 1 for pass 2, in the particles' order (4 bytes per particle each, plus the slack).
  Column pressure_term_;    // p_i / rho_i^2 times M 45/(pi h^6)
  Column inv_density_;      // 1 / rho_i
  LayerSchedule schedule_;  // both passes': they spread over the layers alike
};

FORCELAB_MODEL_END(sph, Sph)
