// wcsph (models/wcsph.h): its pair pass as a kernel of the engine, and the model.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <type_traits>
#include <utility>

#include "engine/model.h"  // compiles this file once per SIMD target
#include "engine/sample.h"
#include "models/wcsph.h"

FORCELAB_MODEL_BEGIN(wcsph)

// The scalar of a value in the model's formulas: double in the reference, float in the passes' vectors.
template <class T>
using Real = std::conditional_t<std::is_same_v<T, double>, double, float>;

// One pair's terms (wcsph.h), each over the factor that every term of its sum shares, which the pass's
// finish (compute's) applies once a particle: i's acceleration over -M 105 / (16 pi h^5), its density rate
// by the continuity equation over the same, and the density diffusion over that times 4 delta h c0.
// Inputs: p / rho^2, rho, the velocity, and with boundary particles 1 for fluid, 0 for boundary. Per pair:
// one square root, one division, ~38 flops (with shifting's sums 4 more products).
template <bool kKinds, bool kLaminar, bool kShifting = false>
struct PairKernel {
  enum Input : int { kPressureTerm, kDensity, kVx, kVy, kVz, kFluid };  // kPressureTerm: p / rho^2
  // With shifting, 4 more: rho0 grad C and rho0 div r (the spacing's volume taken as M / rho0).
  static constexpr int kInputs = kKinds ? 6 : 5, kOutputs = kShifting ? 9 : 5;
  static constexpr auto kShare = [] {
    std::array<int, kOutputs> share;
    share.fill(Share::kOpposite);
    share[3] = Share::kSymmetric;
    if constexpr (kShifting) share[8] = Share::kSymmetric;
    return share;
  }();
  static constexpr bool kZeroBeyondCutoff = true;
  // Two boundary particles add nothing the model reads: at rest, their rates are 0, the diffusion is the
  // fluid's alone, and their accelerations are held at 0 (engine/pair_kernel.h).
  static constexpr int kIdle = kKinds ? kFluid : -1;
  // A cell's homes in one group of up to 9 (a lattice's cells hold 4, 6 or 9): each block's loads of 9 or
  // 10 columns and its 5 sums serve them all (docs/benchmarks.md).
  static constexpr int kMostHomes = 9;
  float cutoff2;           // (2h)^2
  float minus_half_inv_h;  // -1 / (2h)
  float eta2;              // 0.01 h^2
  float minus_viscosity;   // -2 alpha c0 h (the 2 of the mean density)
  float down[3];           // -rho0 g / c0^2 [kg/m^4]: the hydrostatic density difference's factors
  float minus_laminar;     // -4 nu [m^2/s]
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V t = Max(MulAdd(minus_half_inv_h, Sqrt(p.r2), 1.0f), 0.0f);  // 1 - q/2
    const V g = t * t * t;                                              // M G over M 105/(16 pi h^5)
    const V dvx = p.j[kVx] - p.i[kVx], dvy = p.j[kVy] - p.i[kVy], dvz = p.j[kVz] - p.i[kVz];  // v_j - v_i
    const V vdx = MulAdd(dvz, p.dz, MulAdd(dvy, p.dy, dvx * p.dx));                           // v_ij . x_ij
    const V gs = g / ((p.i[kDensity] + p.j[kDensity]) * (p.r2 + eta2));
    // x_j - x_i times this is i's acceleration over -M 105 / (16 pi h^5): pressure, and the artificial
    // viscosity where they approach
    const V s = MulAdd(g, p.i[kPressureTerm] + p.j[kPressureTerm], minus_viscosity * Min(vdx, 0.0f) * gs);
    out[0] = s * p.dx, out[1] = s * p.dy, out[2] = s * p.dz;
    const V gsr2 = gs * p.r2;
    if constexpr (kLaminar) {
      const V l = minus_laminar * gsr2;
      out[0] = MulAdd(l, dvx, out[0]), out[1] = MulAdd(l, dvy, out[1]), out[2] = MulAdd(l, dvz, out[2]);
    }
    out[3] = g * vdx;  // M (v_j - v_i) . grad_i W over M 105 / (16 pi h^5)
    // rho_j - rho_i less the hydrostatic difference rho0 g . (x_j - x_i) / c0^2
    const V psi =
        MulAdd(down[2], p.dz, MulAdd(down[1], p.dy, MulAdd(down[0], p.dx, p.j[kDensity] - p.i[kDensity])));
    V d = psi * gsr2;
    if constexpr (kKinds) d = d * (p.i[kFluid] * p.j[kFluid]);  // fluid pairs only
    out[4] = d;
    // M grad_i W_ij = G M (x_j - x_i), and -M x_ij . grad_i W_ij = G M r^2, over M 105 / (16 pi h^5)
    if constexpr (kShifting) {
      out[5] = g * p.dx, out[6] = g * p.dy, out[7] = g * p.dz;
      out[8] = g * p.r2;
    }
  }
};

// Adami et al.'s (2012) wall pressure, as sums over each particle's fluid neighbours (the weight input:
// 1 for fluid, 0 for boundary): sum_f W p_f, sum_f W g . (x_i - x_f) and sum_f W, with W the Wendland C2
// kernel less its constant (Shepard's normalisation divides it out). Inputs: the fluid's pressure (0 on the
// boundary, so that i's sum has p_f alone: i takes W (p_i + p_f) w_f) and the weight. Meaningful on the
// boundary particles only. kOneSided, for the gather pass (a boundary home's sums over fluid candidates
// alone): the fluid's pressure the one input, i's sum W p_f, the same bits with two loads, an addition and
// three multiplications less a pair. Per pair: one square root, ~15 flops.
template <bool kOneSided = false>
struct WallKernel {
  enum Input : int { kFluidPressure, kFluid };
  static constexpr int kInputs = kOneSided ? 1 : 2, kOutputs = 3, kWeight = kOneSided ? -1 : kFluid;
  static constexpr std::array<int, kOutputs> kShare = {Share::kSymmetric, Share::kOpposite,
                                                       Share::kSymmetric};
  static constexpr bool kZeroBeyondCutoff = true;
  float cutoff2;     // (2h)^2
  float half_inv_h;  // 1 / (2h)
  float up[3];       // -g, m/s^2
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V t = Max(1.0f - half_inv_h * Sqrt(p.r2), 0.0f);  // 1 - q/2, so 2q + 1 = 5 - 4t (4t exact)
    const V t2 = t * t, w = t2 * t2 * MulAdd(-4.0f, t, 5.0f);
    if constexpr (kOneSided)
      out[0] = w * p.j[kFluidPressure];
    else
      out[0] = w * (p.i[kFluidPressure] + p.j[kFluidPressure]);
    out[1] = w * MulAdd(up[2], p.dz, MulAdd(up[1], p.dy, up[0] * p.dx));  // g . (x_i - x_j)
    out[2] = w;
  }
};

class Wcsph final : public ForceModel {
 public:
  static constexpr std::string_view kName = "wcsph",
                                    kDescription =
                                        "weakly compressible SPH: Wendland C2, continuity with density "
                                        "diffusion, Tait, artificial viscosity, boundary particles at "
                                        "Adami's pressure";
  static std::vector<ParamSpec> parameters() {
    return {
        {"particle_mass", 1000.0 * 0.0036535 * 0.0036535 * 0.0036535, "kg", 0.0, kInf, true,
         "mass M of every particle; with rest_density it sets the spacing dp = (M / rho0)^(1/3) (default: "
         "the seed's 3.6535 mm at 1000 kg/m^3)"},
        {"rest_density", 1000.0, "kg/m^3", 0.0, kInf, true, "rest density rho0 of Tait's equation"},
        {"sound_speed", 20.0, "m/s", 0.0, kInf, true,
         "c0 of Tait's equation (B = c0^2 rho0 / 7): at least 10 times the flow's largest speed (Monaghan "
         "1994)"},
        {"smoothing_length", 1.3, "1", 0.5, 3.0, false,
         "h in spacings dp; the Wendland C2 kernel reaches 2h (Dehnen & Aly 2012)"},
        {"alpha", 0.02, "1", 0.0, kInf, false,
         "Monaghan's (1992) artificial viscosity; at 0.01 (DualSPHysics's) Lobovsky's dam break blew up "
         "after its impact (docs/validation.md)"},
        {"delta", 0.1, "1", 0.0, kInf, false,
         "density diffusion (Molteni & Colagrossi 2009; Fourtakas et al. 2019's hydrostatic correction)"},
        {"pressure_floor", 0.0, "Pa", -kInf, kInf, false,
         "least pressure, and no density falls below Tait's for it: 0 holds no tension (SPHERIC Test 2 blew "
         "up at its impact with Tait's tension, as DualSPHysics and PySPH keep it; -inf keeps it: "
         "docs/validation.md)"},
        {"wall_extrapolation", 1.0, "1", 0.0, 1.0, false,
         "1: a boundary particle's pressure extrapolated from its fluid neighbours' (Adami et al. 2012), "
         "p_w = sum_f (p_f + rho0 g . (x_w - x_f)) W / sum_f W, at least 0, and its density Tait's for it; "
         "0: its own density by the continuity equation (the dynamic boundary condition, Crespo et al. "
         "2007)"},
        {"laminar_viscosity", 0.0, "m^2/s", 0.0, kInf, false,
         "kinematic viscosity nu of Lo & Shao's (2002) laminar term; 0 skips it (water: 1e-6)"},
        {"shifting", 0.0, "1", 0.0, kInf, false,
         "A of particle shifting (Lind et al. 2012, in Skillen et al.'s 2013 form, as DualSPHysics's 2): "
         "each step the fluid moves by -A h |v| dt grad C; 0 skips it"},
        {"shifting_surface", 2.75, "1", 0.0, 3.0, false,
         "shifting's free-surface threshold on div r (3 inside the fluid): none below it, in full from 3, "
         "linear between (DualSPHysics's 2.75 for 3D)"},
    };
  }

  // 512 particles of water at their spacing, jittered by 5% of it, in zero gravity with no walls.
  static ModelTesting testing() {
    ModelTesting t(free_block_scene(8, 0.0036535, "cubic", 0.05, 0.00002));
    t.stiffness = "sound_speed";
    t.stability_stiffnesses = {10.0, 20.0, 40.0};
    // A layer at rest on a floor of boundary particles (layer.wcsph.toml): the free block, whose
    // densities start at rho0 with no pressure, barely moves at any step.
    t.stability_scene = "layer";
    t.skips = {"wcsph.delta=0", "wcsph.alpha=0"};
    return t;
  }

  explicit Wcsph(const ParamValues& v)
      : mass_(param(v, "particle_mass")),
        rho0_(param(v, "rest_density")),
        c0_(param(v, "sound_speed")),
        b_(c0_ * c0_ * rho0_ / 7.0),
        h_(param(v, "smoothing_length") * std::cbrt(mass_ / rho0_)),
        alpha_(param(v, "alpha")),
        delta_(param(v, "delta")),
        nu_(param(v, "laminar_viscosity")),
        extrapolate_(param(v, "wall_extrapolation") >= 0.5),
        floor_(param(v, "pressure_floor")),
        shift_(param(v, "shifting")),
        shift_surface_(param(v, "shifting_surface")),
        least_density_(floor_ > -b_ ? float(density_of(floor_)) : 0.0f) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return mass_; }
  float interaction_radius() const override { return float(2.0 * h_); }
  bool supports(Kind) const override { return true; }
  // Rows of 2.33 radii (sph's): its pair pass measured faster than with 1 (the walls' pass slower, measured
  // before a cell of its plan spanned 3 of a row; docs/benchmarks.md).
  int grid_split_x() const override { return 3; }

  // Gravity for the diffusion's hydrostatic correction; one mass for every kind, no walls.particles.
  void attach_walls(const External& e) override {
    ForceModel::attach_walls(e);
    for (int k = 0; k < 3; ++k) gravity_[k] = e.gravity[k];
  }
  // A new state starts in hydrostatic balance (hydrostatic_start); a resumed one keeps its densities.
  void attach(ParticleSet& p) override {
    const bool fresh = p.find_column("density") == ParticleSet::npos;
    density_ = p.add_integrated("density");
    pressure_ = p.add_column("pressure", true);
    if (fresh) {
      std::fill_n(p.column(density_.value).data(), p.size(), float(rho0_));
      hydrostatic_start(p);
    }
  }

  void compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) override {
    const std::size_t n = p.size();
    term_.resize(n + ParticleSet::kSlack);
    diffusion_.resize(n + ParticleSet::kSlack);
    const std::size_t kinds = p.kinds();
    const float* kind = kinds == ParticleSet::npos ? nullptr : p.column(kinds).data();
    float* state = p.column(density_.value).data();
    // A boundary particle's density as the pass sees it: no less than rho0 (a wall pushes, never pulls).
    const float* rho = state;
    if (kind) {
      wall_density_.resize(n + ParticleSet::kSlack);
      fluid_.resize(n + ParticleSet::kSlack);
      rho = wall_density_.data();
    }
    float *pressure = p.column(pressure_).data(), *term = term_.data();
    const bool walls = kind && extrapolate_;
    if (walls) {
      fluid_pressure_.resize(n + ParticleSet::kSlack);
      for (auto& v : wall_sums_) v.resize(n + ParticleSet::kSlack);
    }
    float* fluid_pressure = fluid_pressure_.data();
    // The state's pressures count in the pair pass's time (they are its inputs), the walls' pass alone in
    // its own: the profile's entries of a model are its passes, each called once an evaluation (the
    // bench's pairs per second per pass).
    std::optional<ScopedTimer> timer;
    timer.emplace(profile, "wcsph.pair");
    // Each particle's pressure and p / rho^2, and with boundary particles the densities the pass reads, 1
    // for fluid (kind 0) and 0 for boundary, and for the walls' pass the fluid's pressure.
    engine::with_flags(
        [&]<bool kKinds, bool kWalls>() {
          constexpr int kIn = kKinds ? 2 : 1, kOut = kKinds ? (kWalls ? 5 : 4) : 2;
          std::array<const float*, kIn> in{state};
          std::array<float*, kOut> out{pressure, term};
          if constexpr (kKinds) {
            in[1] = kind, out[2] = wall_density_.data(), out[3] = fluid_.data();
            if constexpr (kWalls) out[4] = fluid_pressure;
          }
          const auto state_of = [&](const auto& x, auto& y) {
            using V = std::decay_t<decltype(x[0])>;
            V r = x[0];
            if constexpr (kKinds) r = IfAtMost(x[1], 0.0f, r, Max(r, float(rho0_)));
            y[0] = pressure_of(r);
            y[1] = pressure_term(y[0], r);
            if constexpr (kKinds) {
              y[2] = r, y[3] = IfAtMost(x[1], 0.0f, V(1.0f), V(0.0f));
              if constexpr (kWalls) y[4] = IfAtMost(x[1], 0.0f, y[0], V(0.0f));
            }
          };
          for_each_chunk(n, [&](std::size_t b, std::size_t m) {
            engine::map_particles<kIn, kOut>(std::uint32_t(b), std::uint32_t(b + m), in, out, state_of);
          });
        },
        kind != nullptr, walls);
    if (walls) {
      timer.reset();
      ScopedTimer walls_timer(profile, "wcsph.walls");
      // Each boundary particle's pressure and density as soon as its sums are final (the pass reads
      // fluid_pressure, not these). Its integrated density goes on by the continuity equation, read by
      // nothing but the probes' weights V_j = M / rho_j.
      const Finish wall_done = [&](std::uint32_t b, std::uint32_t e) {
        engine::map_particles<3, 3>(b, e, {wall_sums_[0].data(), wall_sums_[1].data(), wall_sums_[2].data()},
                                    {pressure, wall_density_.data(), term}, [&](const auto& sum, auto& out) {
                                      out[0] = wall_pressure(sum[0], sum[1], sum[2]);
                                      out[1] = density_of(out[0]);
                                      out[2] = pressure_term(out[0], out[1]);
                                    });
      };
      plan_.plan(grid, kind);
      engine::gather_pass(grid, wall_kernel<true>(),
                          PassColumns<WallKernel<true>::kInputs, 3>{
                              p.x.data(),
                              p.y.data(),
                              p.z.data(),
                              {fluid_pressure},
                              {wall_sums_[0].data(), wall_sums_[1].data(), wall_sums_[2].data()}},
                          plan_, wall_done);
      // The boundary particles no fluid reaches: every sum 0.
      const float alone_pressure = wall_pressure(0.0f, 0.0f, 0.0f),
                  alone_density = density_of(alone_pressure),
                  alone_term = pressure_term(alone_pressure, alone_density);
      const auto& alone = plan_.alone();
      for_each_chunk(alone.size(), [&](std::size_t b, std::size_t m) {
        for (std::size_t r = b; r < b + m; ++r) {
          const auto [first, stop] = alone[r];
          std::fill(pressure + first, pressure + stop, alone_pressure);
          std::fill(wall_density_.data() + first, wall_density_.data() + stop, alone_density);
          std::fill(term + first, term + stop, alone_term);
        }
      });
      timer.emplace(profile, "wcsph.pair", ScopedTimer::kGoesOn);
    }
    float *rate = p.column(density_.rate).data(), *diffusion = diffusion_.data();
    const float gradient = float(this->gradient()), minus_gradient = -gradient,
                diffusion_factor = float(this->diffusion());
    // The sums' factors, and no density falls below the pressure floor's (a wall's below rho0): under it
    // the pressure is the floor's whatever the density, so a density further down would be a memory of
    // expansion that the particle has to be compressed out of before it pushes back. At a floor of 0, fluid
    // spread thin in a splash (SPHERIC Test 2's at 0.5-1 s: 3,082 of its particles under 900 kg/m^3 at 1
    // s, some below 0) met a wall with no pressure and went through it.
    const float least = least_density_, rho0 = float(rho0_);
    const Finish done = [&](std::uint32_t b, std::uint32_t e) {
      engine::with_flags(
          [&]<bool kKinds>() {
            std::array<const float*, kKinds ? 7 : 6> in{p.ax.data(), p.ay.data(), p.az.data(),
                                                        rate,        diffusion,   state};
            if constexpr (kKinds) in[6] = kind;
            engine::map_particles<kKinds ? 7 : 6, 4>(
                b, e, in, {p.ax.data(), p.ay.data(), p.az.data(), rate}, [&](const auto& x, auto& y) {
                  using V = std::decay_t<decltype(x[0])>;
                  y[0] = x[0] * minus_gradient, y[1] = x[1] * minus_gradient, y[2] = x[2] * minus_gradient;
                  const V r = gradient * (diffusion_factor * x[4] - x[3]);
                  V limit(least);
                  if constexpr (kKinds) limit = IfAtMost(x[6], 0.0f, limit, V(rho0));
                  y[3] = IfAtMost(x[5], limit, Max(r, 0.0f), r);
                });
          },
          kind != nullptr);
      finish(b, e);
    };
    if (shift_ > 0.0)
      for (auto& v : shift_sums_) v.resize(n + ParticleSet::kSlack);
    const std::array<float*, 9> outputs = {p.ax.data(),
                                           p.ay.data(),
                                           p.az.data(),
                                           rate,
                                           diffusion,
                                           shift_sums_[0].data(),
                                           shift_sums_[1].data(),
                                           shift_sums_[2].data(),
                                           shift_sums_[3].data()};
    engine::with_flags(
        [&]<bool kKinds, bool kLaminar, bool kShifting>() {
          using K = PairKernel<kKinds, kLaminar, kShifting>;
          std::array<const float*, K::kInputs> in;
          const std::array<const float*, 6> all = {term,        rho,         p.vx.data(),
                                                   p.vy.data(), p.vz.data(), kind ? fluid_.data() : nullptr};
          std::copy_n(all.begin(), K::kInputs, in.begin());
          std::array<float*, K::kOutputs> out;
          std::copy_n(outputs.begin(), K::kOutputs, out.begin());
          engine::block_pass(
              grid, schedule_, kernel<kKinds, kLaminar, kShifting>(),
              PassColumns<K::kInputs, K::kOutputs>{p.x.data(), p.y.data(), p.z.data(), in, out}, n,
              PassPhases{.after_pass = &done});
        },
        kind != nullptr, nu_ > 0.0, shift_ > 0.0);
  }

  // Particle shifting (Lind et al. 2012; Skillen et al. 2013), from the step's last evaluation: each fluid
  // particle moves by dr = -A h |v| dt grad C, grad C = sum_j V_j grad_i W_ij with V_j = M / rho0, each
  // component at most 0.1 dp; near the free surface, where div r = -sum_j V_j x_ij . grad_i W_ij falls
  // from its 3 inside the fluid, by the factor (div r - s) / (3 - s), none below s = shifting_surface
  // (DualSPHysics's form; its ShiftCoef -2 is A = 2).
  void after_step(ParticleSet& p, double dt) override {
    if (!(shift_ > 0.0)) return;
    const std::size_t kinds = p.kinds();
    const float* kind = kinds == ParticleSet::npos ? nullptr : p.column(kinds).data();
    const double dp = std::cbrt(mass_ / rho0_), limit = 0.1 * dp, scale = shift_ * h_ * dt / rho0_,
                 gradient = this->gradient();
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      for (std::size_t i = b; i < b + m; ++i) {
        if (kind && kind[i] != float(std::uint8_t(Kind::kFluid))) continue;
        const double div = gradient * shift_sums_[3][i] / rho0_;
        if (div <= shift_surface_) continue;
        const double ramp = std::min(1.0, (div - shift_surface_) / (3.0 - shift_surface_));
        const double speed =
            std::sqrt(double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i]);
        const double f = -scale * speed * ramp;
        float* x[3] = {&p.x[i], &p.y[i], &p.z[i]};
        for (int a = 0; a < 3; ++a)
          *x[a] += float(std::clamp(f * gradient * shift_sums_[std::size_t(a)][i], -limit, limit));
      }
    });
  }

  // The pass's kernel over every pair in double precision, from the same densities.
  std::vector<std::array<double, 3>> reference_accelerations(const ParticleSet& p,
                                                             const UniformGrid& grid) const override {
    ReferenceState s(p);
    const std::size_t n = p.size(), kinds = p.kinds();
    std::vector<double> pressure(n), term(n), rho(n), kind(n, 0.0), rate(n), diffusion(n);
    std::vector<double> fluid_pressure(n), fluid(n);
    for (std::size_t i = 0; i < n; ++i) {
      kind[i] = kinds == ParticleSet::npos ? 0.0 : p.column(kinds)[i];
      rho[i] = p.column(density_.value)[i];
      if (kind[i] != 0.0) rho[i] = std::max(rho[i], rho0_);
      pressure[i] = pressure_of(rho[i]);
      term[i] = pressure_term(pressure[i], rho[i]);
      fluid[i] = kind[i] == 0.0 ? 1.0 : 0.0, fluid_pressure[i] = fluid[i] * pressure[i];
    }
    if (kinds != ParticleSet::npos && extrapolate_) {
      std::array<std::vector<double>, 3> sums;
      for (auto& v : sums) v.assign(n, 0.0);
      engine::reference_pass(
          wall_kernel(),
          ReferenceColumns<WallKernel<>::kInputs, 3>{s.x.data(),
                                                     s.y.data(),
                                                     s.z.data(),
                                                     {fluid_pressure.data(), fluid.data()},
                                                     {sums[0].data(), sums[1].data(), sums[2].data()}},
          n, grid.periodic());
      for (std::size_t i = 0; i < n; ++i)
        if (fluid[i] == 0.0) {
          pressure[i] = wall_pressure(sums[0][i], sums[1][i], sums[2][i]);
          rho[i] = density_of(pressure[i]);
          term[i] = pressure_term(pressure[i], rho[i]);
        }
    }
    engine::with_flags(
        [&]<bool kKinds, bool kLaminar>() {
          using K = PairKernel<kKinds, kLaminar>;
          std::array<const double*, K::kInputs> in;
          const std::array<const double*, 6> all = {term.data(), rho.data(),  s.vx.data(),
                                                    s.vy.data(), s.vz.data(), fluid.data()};
          std::copy_n(all.begin(), K::kInputs, in.begin());
          engine::reference_pass(kernel<kKinds, kLaminar>(),
                                 ReferenceColumns<K::kInputs, 5>{
                                     s.x.data(),
                                     s.y.data(),
                                     s.z.data(),
                                     in,
                                     {s.ax.data(), s.ay.data(), s.az.data(), rate.data(), diffusion.data()}},
                                 n, grid.periodic());
        },
        kinds != ParticleSet::npos, nu_ > 0.0);
    const double minus_gradient = -gradient();
    for (std::size_t i = 0; i < n; ++i)
      for (double* a : {&s.ax[i], &s.ay[i], &s.az[i]}) *a *= minus_gradient;
    return s.accelerations();
  }

  // The fields at x from the fluid particles with the pass's kernel, Wendland C2: V_j W = M W / rho_j; the
  // pressure from the boundary particles too, which carry the wall's (a sensor on a wall reads theirs).
  std::optional<FieldSample> sample(const ParticleSet& p, const UniformGrid& grid,
                                    const Vec3f& x) const override {
    const double support = 2.0 * h_, scale = mass_ * 21.0 / (16.0 * std::numbers::pi * h_ * h_ * h_);
    const auto rho = p.column(density_.value);
    return shepard_sample(
        p, grid, x, float(support * support), rho, p.column(pressure_),
        [&](std::uint32_t j, float r2) {
          const double q = std::sqrt(double(r2)) / h_, t = std::max(1.0 - 0.5 * q, 0.0);
          return scale * t * t * t * t * (2.0 * q + 1.0) / rho[j];
        },
        true);
  }

  // Monaghan's CFL with the force limit: dt = 0.15 min(h / (c0 + |v|max), sqrt(h / |a|max)), and with the
  // laminar term 0.125 h^2 / nu. DualSPHysics's CFL number 0.2 left the measured critical dt of the seed
  // scene at 0.80-0.88 of the estimate (leapfrog, symplectic Euler; docs/validation.md); 0.15 puts it
  // above.
  double stable_dt(const StateBounds& b) const override {
    double dt = h_ / (c0_ + b.max_speed);
    if (b.max_acceleration > 0.0) dt = std::min(dt, std::sqrt(h_ / b.max_acceleration));
    dt *= 0.15;
    if (nu_ > 0.0) dt = std::min(dt, 0.125 * h_ * h_ / nu_);
    return dt;
  }

 private:
  // Under gravity along -z, each fluid particle's density starts at Tait's for the hydrostatic pressure
  // rho0 g d at its depth d below the water's surface over it: the highest fluid particle within half a
  // spacing of its x and y, plus half a spacing; a boundary particle under water as well, so that a floor
  // holds the water above it from the start. So a column at rest stays at rest, where one at rho0 falls into
  // its own compression and rings at the sound's period, 4 H / c0 (measured: the pressure of a 7 cm layer
  // 15-28% over rho0 g d after 0.45 s).
  void hydrostatic_start(ParticleSet& p) const {
    const double g = -gravity_[2], dp = std::cbrt(mass_ / rho0_);
    if (!(g > 0.0) || gravity_[0] != 0.0 || gravity_[1] != 0.0) return;
    const float* kind = p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
    auto fluid = [&](std::size_t i) { return !kind || kind[i] == float(std::uint8_t(Kind::kFluid)); };
    auto column = [&](std::size_t i) {
      return std::pair{std::llround(std::floor(p.x[i] / dp)), std::llround(std::floor(p.y[i] / dp))};
    };
    std::map<std::pair<long long, long long>, double> top;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (fluid(i)) {
        auto [it, fresh] = top.try_emplace(column(i), p.z[i]);
        if (!fresh) it->second = std::max(it->second, double(p.z[i]));
      }
    float* rho = p.column(density_.value).data();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (const auto at = top.find(column(i)); at != top.end()) {
        const double depth = std::max(0.0, at->second + 0.5 * dp - p.z[i]);
        rho[i] = float(density_of(rho0_ * g * depth));
      }
  }

  // Adami et al.'s wall pressure from WallKernel's sums, at least 0 (a wall pushes, never pulls), and 0
  // with no fluid in reach (every sum 0). T: float, double or a vector of floats.
  template <class T>
  T wall_pressure(T pressure_sum, T hydrostatic_sum, T weight_sum) const {
    using S = Real<T>;
    return Max((pressure_sum + S(rho0_) * hydrostatic_sum) / Max(weight_sum, std::numeric_limits<S>::min()),
               S(0));
  }
  // Tait's density for pressure p: rho0 itself at 0.
  template <class T>
  T density_of(T pressure) const {
    using S = Real<T>;
    return S(rho0_) * Pow(S(1) + pressure * S(1.0 / b_), S(1.0 / 7.0));
  }
  template <bool kOneSided = false>
  WallKernel<kOneSided> wall_kernel() const {
    return {float(4.0 * h_ * h_),
            float(0.5 / h_),
            {-float(gravity_[0]), -float(gravity_[1]), -float(gravity_[2])}};
  }
  // Tait's pressure at density rho, at least the floor. T: float, double or a vector of floats.
  template <class T>
  T pressure_of(T rho) const {
    using S = Real<T>;
    const T r = rho / S(rho0_), r2 = r * r, r4 = r2 * r2;
    return Max(T(S(floor_)), S(b_) * (r4 * r2 * r - S(1)));
  }
  // The pressure term's share of a particle, p / rho^2. T: float, double or a vector of floats.
  template <class T>
  static T pressure_term(T pressure, T rho) {
    return pressure / (rho * rho);
  }
  template <bool kKinds, bool kLaminar, bool kShifting = false>
  PairKernel<kKinds, kLaminar, kShifting> kernel() const {
    const double c2 = c0_ * c0_;
    return {float(4.0 * h_ * h_),
            float(-0.5 / h_),
            float(0.01 * h_ * h_),
            float(-2.0 * alpha_ * c0_ * h_),
            {float(-rho0_ * gravity_[0] / c2), float(-rho0_ * gravity_[1] / c2),
             float(-rho0_ * gravity_[2] / c2)},
            float(-4.0 * nu_)};
  }
  // The factors of PairKernel's sums: M 105 / (16 pi h^5), the Wendland C2 gradient's, and the diffusion's
  // 4 delta h c0 (the 2 of psi, the 2 of V_j = 2 M / (rho_i + rho_j)).
  double gradient() const { return mass_ * 105.0 / (16.0 * std::numbers::pi * std::pow(h_, 5)); }
  double diffusion() const { return 4.0 * delta_ * h_ * c0_; }

  double mass_, rho0_, c0_, b_, h_, alpha_, delta_, nu_;  // b_: Tait's B = c0^2 rho0 / 7
  bool extrapolate_;
  double floor_, shift_, shift_surface_;
  float least_density_;  // the fluid's: Tait's at the pressure floor (0 below -B)
  std::array<double, 3> gravity_{};
  ParticleSet::Integrated density_{};
  std::size_t pressure_ = ParticleSet::npos;
  Column term_, diffusion_;           // scratch: p / rho^2, and the diffusion's sums
  Column wall_density_;               // scratch: the densities the pass reads, walls' at >= rho0
  Column fluid_pressure_;             // scratch: the fluid's pressure (0 on walls)
  Column fluid_;                      // scratch: 1 for fluid, 0 for boundary
  std::array<Column, 3> wall_sums_;   // scratch: WallKernel's sums
  GatherPlan plan_;                   // the walls' pass, per build of the grid
  std::array<Column, 4> shift_sums_;  // the last evaluation's rho0 grad C and rho0 div r
  LayerSchedule schedule_;
};

FORCELAB_MODEL_END(wcsph, Wcsph)
