#include "integrators/rk4.h"

#include "core/columns.h"

namespace forcelab {

void Rk4::attach(ParticleSet& p) {
  for (int k = 0; k < 3; ++k) {
    const char axis = "xyz"[k];
    x0_[k] = p.add_column(std::string("rk4.x0.") + axis);
    v0_[k] = p.add_column(std::string("rk4.v0.") + axis);
    sum_x_[k] = p.add_column(std::string("rk4.sum_x.") + axis);
    sum_v_[k] = p.add_column(std::string("rk4.sum_v.") + axis);
  }
}

Rk4::Saved Rk4::saved(ParticleSet& p, int k) const {
  return {p.column(x0_[k]).data(), p.column(v0_[k]).data(), p.column(sum_x_[k]).data(),
          p.column(sum_v_[k]).data()};
}

void Rk4::stage(ParticleSet& p, float w, float c, bool first) const {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  for (int k = 0; k < 3; ++k) {
    const Saved s = saved(p, k);
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      auto X = segment(x[k], b, m), V = segment(v[k], b, m), A = segment(a[k], b, m);
      auto X0 = segment(s.x0, b, m), V0 = segment(s.v0, b, m), SX = segment(s.sum_x, b, m),
           SV = segment(s.sum_v, b, m);
      if (first) {
        X0 = X;
        V0 = V;
        SX = V;
        SV = A;
      } else {
        SX += w * V;
        SV += w * A;
      }
      X = X0 + c * V;  // before V changes: the stage's position uses the stage's velocity
      V = V0 + c * A;
    });
  }
}

void Rk4::advance(ParticleSet& p, float dt, const Evaluate& evaluate) {
  const float half = 0.5f * dt;
  stage(p, 1.0f, half, true);  // sums = k1, state = y0 + dt/2 k1
  evaluate(p, {}, {});
  stage(p, 2.0f, half, false);  // sums += 2 k2, state = y0 + dt/2 k2
  evaluate(p, {}, {});
  stage(p, 2.0f, dt, false);  // sums += 2 k3, state = y0 + dt k3
  evaluate(p, {}, {});
  // y1 = y0 + dt/6 (sums + k4)
  const float sixth = dt / 6.0f;
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  for (int k = 0; k < 3; ++k) {
    const Saved s = saved(p, k);
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      segment(x[k], b, m) = segment(s.x0, b, m) + sixth * (segment(s.sum_x, b, m) + segment(v[k], b, m));
      segment(v[k], b, m) = segment(s.v0, b, m) + sixth * (segment(s.sum_v, b, m) + segment(a[k], b, m));
    });
  }
}

}  // namespace forcelab
