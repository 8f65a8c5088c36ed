#include "core/external.h"

#include "core/columns.h"

namespace forcelab {

void add_external(ParticleSet& p, const External& e) {
  const auto x = p.position(), v = p.velocity(), a = p.acceleration();
  if (e.has_gravity())
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      for (int k = 0; k < 3; ++k) segment(a[k], b, m) += e.gravity[k];
    });
  if (!e.walls) return;
  const float kw = e.wall_stiffness, cw = e.wall_damping;
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    for (int k = 0; k < 3; ++k) {
      const float lo = e.box_min[k], hi = e.box_max[k];
      for (std::size_t i = b; i < b + m; ++i) {
        const float xi = x[k][i];
        if (xi < lo)  // inward normal +e_k
          a[k][i] += kw * (lo - xi) - cw * v[k][i];
        else if (xi > hi)  // inward normal -e_k: v_n = -v
          a[k][i] -= kw * (xi - hi) + cw * v[k][i];
      }
    }
  });
}

double external_potential_energy(const ParticleSet& p, const External& e, double mass) {
  double c[3];
  for (int k = 0; k < 3; ++k) c[k] = e.gravity[k] < 0.0f ? e.box_min[k] : e.box_max[k];
  const float* x[3] = {p.x.data(), p.y.data(), p.z.data()};
  double gravity = 0.0, walls = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double xi = x[k][i];
      gravity -= double(e.gravity[k]) * (xi - c[k]);
      if (e.walls) {
        const double d = xi < e.box_min[k] ? e.box_min[k] - xi : xi > e.box_max[k] ? xi - e.box_max[k] : 0.0;
        walls += d * d;
      }
    }
  return mass * (gravity + 0.5 * double(e.wall_stiffness) * walls);
}

}  // namespace forcelab
