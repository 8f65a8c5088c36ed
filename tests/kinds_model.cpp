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
