"""The Verlet scheme's one pair pass: continuity and momentum in one walk over the neighbours.

For fluid particle i at state n (x^n, v^n, rho^n; the walls' Adami states of this step's wall
pass), one walk over its fluid and wall neighbours sums the terms of the density pass
(density.py: d rho_i/dt = rho_i m sum_j (1/rho_j) v_ij . grad_i W_ij + D_i, the free-surface
flag, the shifting gradient) and of the interaction pass (momentum.py: dv_i/dt with the pressure
of rho^n, the stable step, the wall gap) at once: the same pair functions, so the two schemes
share every term. The pressure floor and the tensile switch read a neighbour's free-surface flag
of the previous step (``State.surface_flag``), the only thing a single pass cannot know of its
neighbours. A wall particle of a recorded structure walks its fluid neighbours for the force
alone. ``finish`` (integrate.py) then takes the Verlet step with the rates this pass leaves in
``State.a`` and ``Scratch.density_rate`` (``warpsph.options.TimeIntegration``).
"""

import warp as wp

from .common import neighbour_sum, pair_pass, sums_struct, toolkit
from .density import density_terms
from .momentum import interaction_terms
from .types import FLUID, Clock, Counters


def make_fused_kernel(features):
    tk = toolkit(features)
    State, Tables, Scratch, Params = tk.State, tk.Tables, tk.Scratch, tk.Params
    density = density_terms(features)
    momentum = interaction_terms(features)
    forces = features.force_bodies

    Sums = sums_struct(features, "FusedSums", {"density": density.Sums, "momentum": momentum.Sums})

    @wp.func(inline=True)
    def pair(
        sums: Sums, j: int, group: int, d: tk.vec, r2: tk.real, s: State, w: Scratch, p: Params
    ):
        sums.density = density.pair(sums.density, j, group, d, r2, s, w, p)
        sums.momentum = momentum.pair(sums.momentum, j, group, d, r2, s, w, p)
        return sums

    both = neighbour_sum(features, pair, Sums)
    structure = neighbour_sum(features, momentum.pair, momentum.Sums)

    @wp.func(inline=True)
    def particle(
        i: int, s: State, m: Tables, w: Scratch, p: Params, clock: Clock, counters: Counters
    ):
        density.defaults(i, s, w)
        w.dt_local[i] = tk.real(1.0e30)
        if momentum.skip(i, s, m):
            return
        if s.body[i] != FLUID:  # a wall particle of a recorded structure: its force only
            if wp.static(forces):
                wall = momentum.begin(i, True, s, w, p)
                wall = structure(s.x[i], 1, wall, s, w, p)
                momentum.end(i, True, wall, s, w, p)
            return
        sums = Sums()
        sums.density = density.begin(i, s, w, p, clock, counters)
        sums.momentum = momentum.begin(i, False, s, w, p)
        sums = both(s.x[i], wp.static(tk.groups), sums, s, w, p)
        density.end(i, sums.density, s, w, p, clock)
        momentum.end(i, False, sums.momentum, s, w, p)

    return pair_pass(features, "fused_pass", particle)
