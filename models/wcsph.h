#pragma once
// wcsph: weakly compressible SPH water in the formulation the established codes validate against dam
// breaks (DualSPHysics, and in parts PySPH, SPHinXsys and TrixiParticles): density by the continuity
// equation, Tait's equation of state, Monaghan's artificial viscosity, a density-diffusion term, and
// boundary particles with Adami et al.'s pressure or the dynamic boundary condition. One pair pass per
// evaluation (and with Adami's walls a pass over the pairs of fluid and boundary before it): every term of
// a pair depends only on the state the evaluation starts from (the densities are integrated state).
//
// The Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012), support 2h, h = h_factor dp with the spacing
// dp = (M / rho0)^(1/3):
//   W(r) = 21 / (16 pi h^3) (1 - q/2)^4 (2q + 1),  q = r / h,
//   grad_i W_ij = -G (x_i - x_j),  G = 5 21 / (16 pi h^5) (1 - q/2)^3.
// For each pair within 2h, with v_ij = v_i - v_j, x_ij = x_i - x_j, eta^2 = 0.01 h^2:
//   drho_i/dt = M sum_j v_ij . grad_i W_ij                                          (continuity)
//             + delta h c0 sum_j 2 (rho_j - rho_i - rho0 g . x_ji / c0^2) G V_j      (diffusion, fluid pairs)
//   dv_i/dt   = -M sum_j [ p_i / rho_i^2 + p_j / rho_j^2 + Pi_ij ] grad_i W_ij + g   (Monaghan 1992)
//             + M sum_j 4 nu G r^2 / ((rho_i + rho_j)(r^2 + eta^2)) (v_j - v_i)      (laminar, nu > 0)
//   Pi_ij     = -alpha c0 h min(v_ij . x_ij, 0) / ((r^2 + eta^2) (rho_i + rho_j) / 2)
//   p_i       = B ((rho_i / rho0)^7 - 1),  B = c0^2 rho0 / 7
// The diffusion is Molteni & Colagrossi's (2009) with Fourtakas et al.'s (2019) hydrostatic correction (the
// linearised hydrostatic density difference rho0 g . x_ji / c0^2 taken out, and only between fluid
// particles), with V_j = 2 M / (rho_i + rho_j), so that the pair's two shares are equal and opposite.
// Boundary particles do not move. By default (wall_extrapolation = 1, Adami et al. 2012) a boundary
// particle's pressure is its fluid neighbours' extrapolated to it,
//   p_w = sum_f (p_f + rho0 g . (x_w - x_f)) W_wf / sum_f W_wf,  at least 0 (a wall pushes, never pulls),
// and its density Tait's for p_w. With wall_extrapolation = 0 (Crespo et al. 2007's dynamic boundary
// condition, as DualSPHysics has it) its density follows the continuity equation with its fluid
// neighbours, and its pressure is the equation of state's at no less than rho0.
// Particle shifting (shifting = A > 0, off by default; Lind et al. 2012 in Skillen et al.'s 2013 form, as
// DualSPHysics has it): after each step every fluid particle moves by
//   dr_i = -A h |v_i| dt grad C_i,  grad C_i = sum_j V_j grad_i W_ij,  V_j = M / rho0,
// each component at most 0.1 dp, times (div r_i - s) / (3 - s) near the free surface, where
// div r_i = -sum_j V_j x_ij . grad_i W_ij falls from its 3 inside the fluid, and none below s
// (shifting_surface); the sums over fluid and boundary neighbours, from the step's last evaluation.
// Every parameter's unit, default and source: `forcelab list`.
#include "core/registry.h"

namespace forcelab {

// The model's registry entry (models/builtin.cpp).
ModelEntry wcsph_entry();

}  // namespace forcelab
