"""Interaction pass: momentum, stable-step estimate and the force on structures.

For fluid particle i (sums over fluid and wall neighbours j != i, m_j = m):
  dv_i/dt = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + f_visc,i + g
  Pi_ij = (-Q2 c_ij mu_ij + Q1 mu_ij^2) / rho_ij   if v_ij . x_ij < 0, else 0      (LS-DYNA naming;
  mu_ij = h v_ij . x_ij / (r_ij^2 + 0.01 h^2); c_ij, rho_ij pair means. Monaghan 1992:
  Q2 = alpha (linear), Q1 = beta (quadratic).)
  f_visc,i = sum_j m (mu_i + mu_j) x_ij . grad_i W_ij / (rho_i rho_j (r_ij^2 + 0.01 h^2)) v_ij
  (Morris, Fox & Zhu 1997; wall neighbours enter with their extrapolated no-slip velocity)
Stable step of particle i, before the factor C:
  min(h / (c_i + |v_i| + max_j |mu_ij|), sqrt(h / |a_i|)).
With walls, the distance to the nearest wall particle is kept for the health monitor.

For a wall particle i of a structure whose force is recorded, the same pair terms over its fluid
neighbours give m dv_i/dt, the force the fluid exerts on it: equal and opposite to what it exerts
on the fluid, term by term.
"""

import warp as wp

from .common import toolkit
from .types import FLUID, LOST, TARGET, TIME, WALL_GROUP, scratch_struct, state_struct


def make_interaction_kernel(features):
    tk = toolkit(features)
    real, vec = tk.real, tk.vec
    State = state_struct(features)
    Scratch = scratch_struct(features)
    Params = tk.Params
    artificial = features.artificial_viscosity
    viscous = features.physical_viscosity
    forces = features.force_bodies
    gravity = features.gravity
    walls = features.walls

    @wp.kernel(module="unique", enable_backward=False)
    def interaction(
        s: State,
        w: Scratch,
        p: Params,
        clock: wp.array(dtype=wp.float64),
        part: int,
        parts: int,
    ):
        i = tk.particle_index(wp.tid(), part, parts)
        if i >= s.x.shape[0] or clock[TIME] >= clock[TARGET]:
            return
        b = s.body[i]
        is_wall = b != FLUID
        w.dt_local[i] = real(1.0e30)
        if b == LOST:
            return
        if is_wall:
            if wp.static(forces):
                if w.body_force_slot[b] < 0:
                    return
            else:
                return
        xi = s.x[i]
        vi = s.v[i]
        rho_i = s.rho[i]
        pi_over_rho2 = tk.pressure(rho_i, p) / (rho_i * rho_i)
        c_i = tk.sound_speed(rho_i, p)
        vi_visc = vi
        if wp.static(viscous):
            if is_wall:
                vi_visc = w.v_wall[i]
        acc = vec()
        mu_max = real(0.0)
        gap = p.support_radius
        h = p.smoothing_length
        c = tk.cell_coords(xi, p)
        for group in range(wp.static(tk.groups)):
            j_is_wall = group == WALL_GROUP
            if is_wall and j_is_wall:
                continue  # a structure feels the fluid only
            for row in range(wp.static(tk.rows)):
                for segment in range(wp.static(tk.segments)):
                    span = tk.neighbour_range(c, row, segment, group, p, w.cell_start)
                    for j in range(span[0], span[1]):
                        if j == i:
                            continue
                        d = tk.pair_vector(xi, s.x[j], p)
                        r2 = wp.dot(d, d)
                        if r2 >= p.support_radius * p.support_radius:
                            continue
                        r = wp.sqrt(r2)
                        if wp.static(walls):
                            if j_is_wall:
                                gap = wp.min(gap, r)
                        grad = tk.kernel_gradient(d, r, p)
                        rho_j = s.rho[j]
                        vj = s.v[j]
                        vij = vi - vj
                        coefficient = pi_over_rho2 + tk.pressure(rho_j, p) / (rho_j * rho_j)
                        if wp.static(artificial):
                            approach = wp.dot(vij, d)
                            if approach < real(0.0):
                                mu = h * approach / (r2 + p.regulariser)
                                c_mean = real(0.5) * (c_i + tk.sound_speed(rho_j, p))
                                rho_mean = real(0.5) * (rho_i + rho_j)
                                coefficient += (
                                    -p.av_linear * c_mean * mu + p.av_quadratic * mu * mu
                                ) / rho_mean
                                mu_max = wp.max(mu_max, -mu)
                        acc -= grad * (p.particle_mass * coefficient)
                        if wp.static(viscous):
                            vj_visc = vj
                            if j_is_wall:
                                vj_visc = w.v_wall[j]
                            factor = (
                                p.particle_mass
                                * real(2.0)
                                * p.dynamic_viscosity
                                * wp.dot(d, grad)
                                / (rho_i * rho_j * (r2 + p.regulariser))
                            )
                            acc += (vi_visc - vj_visc) * factor
        if is_wall:
            if wp.static(forces):
                w.force[i] = acc * p.particle_mass
            return
        if wp.static(gravity):
            acc += p.gravity
        s.a[i] = acc
        if wp.static(walls):
            w.wall_gap[i] = gap
        acoustic = h / (c_i + wp.length(vi) + mu_max)
        magnitude = wp.length(acc)
        force_limit = real(1.0e30)
        if magnitude > real(0.0):
            force_limit = wp.sqrt(h / magnitude)
        w.dt_local[i] = wp.min(acoustic, force_limit)

    return interaction
