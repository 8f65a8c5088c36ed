// sph's two passes as pair kernels of the engine, compiled once per SIMD target (Highway), and the model
// around them.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "models/sph.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include "engine/pair_loop-inl.h"
#include "models/sph.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
namespace {

// Pass 1: the poly6 factor (h^2 - r^2)^3 of every pair, on both particles. Per pair: 3 subtractions and 5
// multiplications on the positions.
struct DensityKernel {
  static constexpr int kInputs = 0, kOutputs = 1;
  static constexpr std::array<int, kOutputs> kShare = {+1};
  static constexpr bool kZeroBeyondCutoff = true;
  float cutoff2;  // h^2
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V d = Max(cutoff2 - p.r2, 0.0f);
    out[0] = d * d * d;
  }
};

// Pass 2: pressure and viscosity, equal and opposite. Inputs: c p/rho^2 (c = M 45/(pi h^6)), and with
// viscosity 1/rho and the velocity. Per pair: one sqrt, one division, ~30 flops. r is floored at 1e-6 h.
template <bool kViscous>
struct ForceKernel {
  static constexpr int kInputs = kViscous ? 5 : 1, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {-1, -1, -1};
  static constexpr bool kZeroBeyondCutoff = true;
  float cutoff2, h, r2_floor;
  float mu;  // c mu
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V rr = Sqrt(Max(p.r2, r2_floor));
    // (h - r): squared the spiky gradient's factor, alone the viscosity kernel's
    const V fall = Max(h - rr, 0.0f);
    const V s = (p.i[0] + p.j[0]) * (fall * fall) / rr;
    out[0] = -s * p.dx, out[1] = -s * p.dy, out[2] = -s * p.dz;  // along x_i - x_j
    if constexpr (kViscous) {
      const V w = mu * p.i[1] * fall * p.j[1];  // c mu (h - r)/(rho_i rho_j)
      for (int a = 0; a < 3; ++a) out[a] = MulAdd(w, p.j[2 + a] - p.i[2 + a], out[a]);
    }
  }
};

}  // namespace

// Pass 1, then each particle's density (its own term added), pressure, and pass 2's inputs, as soon as its
// sum is final.
void SphDensityPass(const UniformGrid& grid, LayerSchedule& schedule, const SphPassData& d) {
  const float h2 = d.h * d.h;
  auto finish = [&](std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const float rho = std::max(1.0f, d.density_scale * (d.density[i] + h2 * h2 * h2));
      const float pi = d.rest_pressure + d.gas_stiffness * (rho - d.rest_density);
      d.density[i] = rho;
      d.pressure[i] = pi;
      d.pressure_term[i] = d.pressure_scale * pi / (rho * rho);
      d.inv_density[i] = 1.0f / rho;
    }
  };
  engine::block_pass(grid, schedule, DensityKernel{h2}, PassColumns<0, 1>{d.x, d.y, d.z, {}, {d.density}},
                     d.n, finish);
}

void SphForcePass(const UniformGrid& grid, LayerSchedule& schedule, const SphPassData& d,
                  const Finish& finish) {
  const float h = d.h, floor = (1e-6f * h) * (1e-6f * h);
  const std::array<float*, 3> a = {d.ax, d.ay, d.az};
  if (d.mu > 0.0f)
    engine::block_pass(
        grid, schedule, ForceKernel<true>{h * h, h, floor, d.mu},
        PassColumns<5, 3>{d.x, d.y, d.z, {d.pressure_term, d.inv_density, d.vx, d.vy, d.vz}, a}, d.n,
        LayerSchedule::NoRange{}, &finish);
  else
    engine::block_pass(grid, schedule, ForceKernel<false>{h * h, h, floor, 0.0f},
                       PassColumns<1, 3>{d.x, d.y, d.z, {d.pressure_term}, a}, d.n, LayerSchedule::NoRange{},
                       &finish);
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <cmath>
#include <limits>

#include "models/sph_kernels.h"

namespace forcelab {

HWY_EXPORT(SphDensityPass);
HWY_EXPORT(SphForcePass);

std::vector<ParamSpec> Sph::parameters() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {
      {"particle_mass", 0.00005, "kg", 0.0, inf, true, "mass M of every particle (Table 6.2)"},
      {"rest_density", 1000.0, "kg/m^3", 0.0, inf, true, "rest density rho_rest (Table 6.2)"},
      {"rest_pressure", 0.0, "Pa", -inf, inf, false, "pressure p_rest at rest density (Table 6.2)"},
      {"gas_stiffness", 1.5, "m^2/s^2", 0.0, inf, false,
       "k_gas in p = p_rest + k_gas (rho - rho_rest); sound speed sqrt(k_gas) (Table 6.2)"},
      {"kernel_length", 0.00641, "m", 0.0, inf, true, "smoothing kernel support h (Table 6.2)"},
      {"viscosity", 0.1, "Pa s", 0.0, inf, false,
       "dynamic viscosity mu (not in Table 6.2; see README for the choice); 0 skips the viscosity term"},
  };
}

Sph::Sph(const ParamValues& v)
    : mass_(float(param(v, "particle_mass"))),
      rest_density_(float(param(v, "rest_density"))),
      rest_pressure_(float(param(v, "rest_pressure"))),
      gas_stiffness_(float(param(v, "gas_stiffness"))),
      h_(float(param(v, "kernel_length"))),
      viscosity_(float(param(v, "viscosity"))) {}

void Sph::attach(ParticleSet& p) {
  density_ = p.add_column("density", true);
  pressure_ = p.add_column("pressure", true);
}

void Sph::compute(ParticleSet& p, const UniformGrid& grid, Profile& profile, const Finish& finish) {
  const std::size_t n = p.size();
  pressure_term_.resize(n + ParticleSet::kSlack);
  inv_density_.resize(n + ParticleSet::kSlack);
  const SphPassData d{p.x.data(),
                      p.y.data(),
                      p.z.data(),
                      p.vx.data(),
                      p.vy.data(),
                      p.vz.data(),
                      p.column(density_).data(),
                      p.column(pressure_).data(),
                      p.ax.data(),
                      p.ay.data(),
                      p.az.data(),
                      pressure_term_.data(),
                      inv_density_.data(),
                      n,
                      h_,
                      float(mass_ * kernels::poly6_coefficient(h_)),
                      float(mass_ * kernels::spiky_gradient_coefficient(h_)),
                      rest_pressure_,
                      gas_stiffness_,
                      rest_density_,
                      float(mass_ * kernels::viscosity_laplacian_coefficient(h_)) * viscosity_};
  {
    ScopedTimer t(profile, "sph.density");
    HWY_DYNAMIC_DISPATCH(SphDensityPass)(grid, schedule_, d);
  }
  // Viscosity 0 is another instantiation of the kernel, chosen once per evaluation.
  ScopedTimer t(profile, "sph.force");
  HWY_DYNAMIC_DISPATCH(SphForcePass)(grid, schedule_, d, finish);
}

// Three explicit limits (Monaghan 1992; Mueller et al. 2003), the smallest wins:
//   CFL       0.4 h / (c + |v|max),  c = sqrt(dp/drho) = sqrt(k_gas)
//   force     0.25 sqrt(h / |a|max)
//   viscous   0.125 h^2 rho_rest / mu
double Sph::stable_dt(const StateBounds& b) const {
  const double h = h_;
  double dt = 0.4 * h / (std::sqrt(double(gas_stiffness_)) + b.max_speed);
  if (b.max_acceleration > 0.0) dt = std::min(dt, 0.25 * std::sqrt(h / b.max_acceleration));
  if (viscosity_ > 0.0f) dt = std::min(dt, 0.125 * h * h * rest_density_ / viscosity_);
  return dt;
}

}  // namespace forcelab
#endif  // HWY_ONCE
