#include "integrators/rk4.h"

#include <string>

#include "core/columns.h"

namespace forcelab {

void Rk4::attach(ParticleSet& p) {
  saved_.clear();
  std::array<Saved, 3> x, v;
  for (int k = 0; k < 3; ++k) {
    const std::string axis(1, "xyz"[k]);
    x[k].y0 = p.add_column("rk4.x0." + axis), v[k].y0 = p.add_column("rk4.v0." + axis);
    x[k].sum = p.add_column("rk4.sum_x." + axis), v[k].sum = p.add_column("rk4.sum_v." + axis);
  }
  saved_.insert(saved_.end(), x.begin(), x.end());
  saved_.insert(saved_.end(), v.begin(), v.end());
  for (const auto& q : p.integrated()) {
    const std::string& name = p.column_name(q.value);
    saved_.push_back({p.add_column("rk4.q0." + name), p.add_column("rk4.sum_q." + name)});
  }
}

// y = (x, v, q) and y' = (v, a, q'), component by component; the positions come first, so that a stage
// moves them with the stage's own velocity before it changes.
std::vector<Rk4::Component> Rk4::components(ParticleSet& p) const {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  std::vector<Component> c;
  for (int k = 0; k < 3; ++k) c.push_back({x[k], v[k]});
  for (int k = 0; k < 3; ++k) c.push_back({v[k], a[k]});
  for (const auto& q : p.integrated()) c.push_back({p.column(q.value).data(), p.column(q.rate).data()});
  for (std::size_t n = 0; n < c.size(); ++n)
    c[n].y0 = p.column(saved_[n].y0).data(), c[n].sum = p.column(saved_[n].sum).data();
  return c;
}

void Rk4::stage(ParticleSet& p, float w, float c, bool first) const {
  const std::vector<Component> components = this->components(p);
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    for (const Component& k : components) {
      auto Y = segment(k.y, b, m), Y0 = segment(k.y0, b, m), S = segment(k.sum, b, m);
      const auto R = segment(k.rate, b, m);
      if (first) {
        Y0 = Y;
        S = R;
      } else {
        S += w * R;
      }
      Y = Y0 + c * R;
    }
  });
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
  const std::vector<Component> components = this->components(p);
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    for (const Component& k : components)
      segment(k.y, b, m) = segment(k.y0, b, m) + sixth * (segment(k.sum, b, m) + segment(k.rate, b, m));
  });
}

}  // namespace forcelab
