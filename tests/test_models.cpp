// A test model whose kernel reads both particles' kinds (ParticleSet::kinds()) as an input column: its
// "acceleration" along x is the sum over i's neighbours j within `radius` of kind_i + kind_j, a symmetric
// term, so a fluid particle's is its number of boundary neighbours (tests/kinds_test.cpp).
#include "engine/model.h"  // compiles this file once per SIMD target

FORCELAB_MODEL_BEGIN(kind_count)

struct Kernel {
  static constexpr int kInputs = 1, kOutputs = 3;
  static constexpr std::array<int, kOutputs> kShare = {Share::kSymmetric, Share::kSymmetric,
                                                       Share::kSymmetric};
  float cutoff2;
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    out[0] = p.i[0] + p.j[0], out[1] = p.i[0] * 0.0f, out[2] = p.i[0] * 0.0f;
  }
};

class KindCount final : public ForceModel {
 public:
  static constexpr std::string_view kName = "kind_count",
                                    kDescription = "counts boundary neighbours (a test)";
  static std::vector<ParamSpec> parameters() {
    return {{"radius", 0.01, "m", 0.0, kInf, true, "the cutoff"}};
  }
  static ModelTesting testing() { return ModelTesting(); }
  explicit KindCount(const ParamValues& v) : radius_(float(param(v, "radius"))) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return 1.0; }
  float interaction_radius() const override { return radius_; }
  bool supports(Kind) const override { return true; }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile&, const Finish& finish) override {
    engine::block_pass(grid, schedule_, Kernel{radius_ * radius_},
                       PassColumns<1, 3>{p.x.data(),
                                         p.y.data(),
                                         p.z.data(),
                                         {p.column(p.kinds()).data()},
                                         {p.ax.data(), p.ay.data(), p.az.data()}},
                       p.size(), PassPhases{.after_pass = &finish});
  }
  double stable_dt(const StateBounds&) const override { return 1.0; }

 private:
  float radius_;
  LayerSchedule schedule_;
};

FORCELAB_MODEL_END(kind_count, KindCount)

// A test model with integrated state: each particle carries q (the column "heat"), which starts at the
// particle's x [m] and changes at the rate
//   q'_i = sum_j w(r_ij) (k (q_j - q_i) + s),   w(r) = (1 - r^2/R^2)^2 for r < R,
// exchanged between neighbours (k, equal and opposite: sum_i q_i is conserved) and produced by each pair
// (s). No forces: the particles drift at their velocities. With k = 0 the rate depends on the positions
// alone, so each integrator's order shows in q (tests/integrated_test.cpp).
FORCELAB_MODEL_BEGIN(exchange)

struct ExchangeKernel {
  static constexpr int kInputs = 1, kOutputs = 2;
  static constexpr std::array<int, kOutputs> kShare = {Share::kOpposite, Share::kSymmetric};
  static constexpr bool kZeroBeyondCutoff = true;
  float cutoff2, inv_r2, k, s;
  template <class V>
  void operator()(const Pair<V, kInputs>& p, std::array<V, kOutputs>& out) const {
    const V u = Max(1.0f - p.r2 * inv_r2, 0.0f), w = u * u;
    out[0] = w * k * (p.j[0] - p.i[0]), out[1] = w * s;
  }
};

class Exchange final : public ForceModel {
 public:
  static constexpr std::string_view kName = "exchange", kDescription = "exchanges a tracer (a test)";
  static std::vector<ParamSpec> parameters() {
    return {{"radius", 0.01, "m", 0.0, kInf, true, "the cutoff R"},
            {"k", 10.0, "1/s", 0.0, kInf, false, "exchange rate"},
            {"s", 0.0, "m/s", 0.0, kInf, false, "production per pair"}};
  }
  static ModelTesting testing() { return ModelTesting(free_block_scene(6, 0.004, "cubic", 0.1, 2e-4)); }
  explicit Exchange(const ParamValues& v)
      : radius_(float(param(v, "radius"))), k_(float(param(v, "k"))), s_(float(param(v, "s"))) {}

  std::string_view name() const override { return kName; }
  double particle_mass() const override { return 1.0; }
  float interaction_radius() const override { return radius_; }
  // The claim (true for s = 0 only: with s > 0, `forcelab check` must catch it).
  std::vector<std::string> conserved() const override { return {"heat"}; }
  void attach(ParticleSet& p) override {
    const bool fresh = p.find_column("heat") == ParticleSet::npos;
    q_ = p.add_integrated("heat");
    source_ = p.add_column("exchange.source", true);
    if (fresh)
      for (std::size_t i = 0; i < p.size(); ++i) p.column(q_.value)[i] = p.x[i];
  }
  void compute(ParticleSet& p, const UniformGrid& grid, Profile&, const Finish& finish) override {
    float *rate = p.column(q_.rate).data(), *source = p.column(source_).data();
    const Finish done = [&](std::uint32_t b, std::uint32_t e) {
      for (std::uint32_t i = b; i < e; ++i) rate[i] += source[i], p.ax[i] = p.ay[i] = p.az[i] = 0.0f;
      finish(b, e);
    };
    engine::block_pass(
        grid, schedule_, ExchangeKernel{radius_ * radius_, 1.0f / (radius_ * radius_), k_, s_},
        PassColumns<1, 2>{p.x.data(), p.y.data(), p.z.data(), {p.column(q_.value).data()}, {rate, source}},
        p.size(), PassPhases{.after_pass = &done});
  }
  double stable_dt(const StateBounds&) const override { return 0.1 / (1.0 + 30.0 * double(k_)); }

 private:
  float radius_, k_, s_;
  ParticleSet::Integrated q_{};
  std::size_t source_ = 0;
  LayerSchedule schedule_;
};

FORCELAB_MODEL_END(exchange, Exchange)
