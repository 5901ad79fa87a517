"""Density pass: continuity with a Shepard filter every N steps or every step, or summation.

* "continuity": rho_i^{n+1} = S_i + dt rho_i^n sum_j (m / rho_j) v_ij . grad_i W_ij, with the
  half-step velocities v^{n+1/2} at x^{n+1}; S_i = rho_i^n, except every ``shepard_interval``-th
  step (when ``shepard_reinit``), where S_i is the Shepard filter (Colagrossi & Landrini 2003)
  S_i = sum_j m W_ij / sum_j (m / rho_j) W_ij of the current densities.
* "shepard": the same with the Shepard filter every step (Shepard-normalised summation of the
  continuity densities). The filter alone is a weighted mean of the rho_j and would never see a
  compression; the continuity increment carries it.
* "summation": rho_i = sum_j m W_ij (verification only: deficient at a free surface).
Sums run over fluid and wall neighbours, j = i included (it adds nothing to the continuity sum).
The result goes to ``rho_new`` and is accepted by a second launch, so every thread reads the
densities of the previous step.
"""

import warp as wp

from .common import toolkit
from .types import DT, FLUID, STEP, TARGET, TIME, scratch_struct, state_struct


def make_density_kernels(features):
    tk = toolkit(features)
    real = tk.real
    State = state_struct(features)
    Scratch = scratch_struct(features)
    Params = tk.Params
    mode = features.density
    reinit = features.shepard_reinit

    @wp.kernel(module="unique", enable_backward=False)
    def density_pass(
        s: State,
        w: Scratch,
        p: Params,
        clock: wp.array(dtype=wp.float64),
        counters: wp.array(dtype=wp.int32),
        part: int,
        parts: int,
    ):
        i = tk.particle_index(wp.tid(), part, parts)
        if i >= s.x.shape[0]:
            return
        rho_i = s.rho[i]
        w.rho_new[i] = rho_i
        if clock[TIME] >= clock[TARGET] or s.body[i] != FLUID:
            return
        filter_step = wp.static(mode == "shepard")
        if wp.static(reinit):
            filter_step = counters[STEP] % p.shepard_interval == 0
        xi = s.x[i]
        vi = s.v[i]
        c = tk.cell_coords(xi, p)
        support2 = p.support_radius * p.support_radius
        mass_sum = real(0.0)  # sums without the common mass m
        volume_sum = real(0.0)
        divergence = real(0.0)
        for group in range(wp.static(tk.groups)):
            for row in range(wp.static(tk.rows)):
                for segment in range(wp.static(tk.segments)):
                    span = tk.neighbour_range(c, row, segment, group, p, w.cell_start)
                    for j in range(span[0], span[1]):
                        d = tk.pair_vector(xi, s.x[j], p)
                        r2 = wp.dot(d, d)
                        if r2 < support2:
                            r = wp.sqrt(r2)
                            if wp.static(mode == "summation"):
                                mass_sum += tk.kernel_value(r, p)
                            else:
                                volume = real(1.0) / s.rho[j]
                                gradient = tk.kernel_gradient(d, r, p)
                                divergence += volume * wp.dot(vi - s.v[j], gradient)
                                if filter_step:  # the Shepard sums only where they are used
                                    wij = tk.kernel_value(r, p)
                                    mass_sum += wij
                                    volume_sum += volume * wij
        if wp.static(mode == "summation"):
            w.rho_new[i] = p.particle_mass * mass_sum
        else:
            start = rho_i
            if filter_step:
                start = mass_sum / volume_sum
            w.rho_new[i] = start + real(clock[DT]) * rho_i * p.particle_mass * divergence

    @wp.kernel(module="unique", enable_backward=False)
    def accept_density(s: State, w: Scratch):
        i = wp.tid()
        s.rho[i] = w.rho_new[i]

    return density_pass, accept_density
