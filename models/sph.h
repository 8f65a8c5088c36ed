#pragma once
// sph: the seed's two-pass SPH water model (Algorithm 12, Table 6.2).
//
// Pass 1, over all j with r = |x_i - x_j| < h, j = i included:
//   rho_i = max(1, M * 315/(64 pi h^9) * sum_j (h^2 - r^2)^3)
//   p_i   = max(pressure_floor, p_rest + k_gas (rho_i - rho_rest))    (no floor by default)
// Pass 2, over j != i with r < h:
//   a_i = M sum_j [ (p_i/rho_i^2 + p_j/rho_j^2) 45/(pi h^6) (h - r)^2 (x_i - x_j)/r
//                 + mu (v_j - v_i)/(rho_i rho_j) 45/(pi h^6) (h - r) ]
// r is taken as at least 1e-6 h, so two coincident particles, whose direction is undefined, exert no
// pressure on each other. With boundary particles of another mass (kinds.boundary_mass), M is that of the
// fluid and every sum's term of j is weighed by m_j / M, its own term in pass 1 too.
//
// Walls (walls.particles = true): each face of the domain box within h of particle i stands for boundary
// particles filling the half space beyond it at rho_rest (Akinci et al. 2012, in the limit of a full
// layer; kernels::wall_density_share, wall_gradient), at distance d = t h:
//   rho_i += rho_rest sum_faces wall_density_share(t)
//   a_i   += 2 p_i / rho_i^2 rho_rest sum_faces wall_gradient(t, h) n_face   (n into the fluid)
// the wall's pressure mirrored from i's (p_b = p_i) in pass 2's symmetric pressure term. The penalty walls
// stay; where two faces meet, the quarter space beyond both is counted twice.
#include "core/registry.h"

namespace forcelab {

// The model's registry entry (models/builtin.cpp).
ModelEntry sph_entry();

}  // namespace forcelab
