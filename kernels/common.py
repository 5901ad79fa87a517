"""Device functions every pass shares: grid cells, the neighbour walk, pair vectors, kernel
(and the EOS of eos.py)."""

import functools
from types import SimpleNamespace

import warp as wp

from .eos import make_eos
from .smoothing import make_smoothing
from .types import (
    HALO_PASSES,
    TARGET,
    TIME,
    WALL_GROUP,
    Clock,
    Counters,
    params_struct,
    scalar_types,
    scratch_struct,
    state_struct,
    struct,
    tables_struct,
    tag,
)

CHUNK = 256
"""Particles per block when a pass is shared by several launches (``particle_index``)."""


@functools.cache
def toolkit(features):
    """Device functions closed over the feature set's dimension, precision, kernel and periodicity.

    The sorted grid has cells of at least 2h / R (R = ``cells_per_support``), x fastest, and
    one copy of it per particle group (fluid, then walls when the scene has any; grid.py).
    ``cell_start`` holds, for every key k = group * cells + cell, the first sorted index whose key
    is >= k (empty cells included), so the particles of one group in the consecutive cells c0..c1
    are the contiguous range [cell_start[g + c0], cell_start[g + c1 + 1]). A neighbour search
    therefore visits, per group, (2R + 1)^(dim-1) rows of 2R + 1 cells, one range per row
    (2R + 1 ranges of one cell when x is periodic).
    """
    dim = features.dim
    real, vec = scalar_types(dim, features.precision)
    mat = wp.types.matrix(shape=(dim, dim), dtype=real)  # (the SPS stress, grad v)
    Params = params_struct(dim, features.precision)
    periodic = tuple(features.periodic[:dim])
    shape, gradient_shape = make_smoothing(features.kernel, real)
    reach = features.cells_per_support
    width = 2 * reach + 1
    rows = width ** (dim - 1)
    segments = width if periodic[0] else 1
    groups = 2 if features.walls else 1
    State = state_struct(features)

    @wp.func
    def axis_cell(x: real, lo: real, inv: real, n: int) -> int:
        return wp.clamp(int(wp.floor((x - lo) * inv)), 0, n - 1)

    @wp.func
    def cell_coords(x: vec, p: Params) -> wp.vec3i:
        c = wp.vec3i(0, 0, 0)
        c[0] = axis_cell(x[0], p.domain_lo[0], p.inv_cell_size[0], p.cell_counts[0])
        c[1] = axis_cell(x[1], p.domain_lo[1], p.inv_cell_size[1], p.cell_counts[1])
        if wp.static(dim == 3):
            c[2] = axis_cell(x[2], p.domain_lo[2], p.inv_cell_size[2], p.cell_counts[2])
        return c

    @wp.func
    def cell_index(c: wp.vec3i, p: Params) -> int:
        return c[0] + p.cell_counts[0] * (c[1] + p.cell_counts[1] * c[2])

    @wp.func
    def wrap_axis(c: int, n: int, is_periodic: int) -> int:
        """Cell index along one axis after a step off the grid: wrapped, or -1 if outside."""
        if is_periodic != 0:
            return (c + n) % n
        if c < 0 or c >= n:
            return -1
        return c

    px, py, pz = (int(periodic[k]) if k < dim else 0 for k in range(3))

    @wp.func
    def neighbour_range(
        c: wp.vec3i,
        row: int,
        segment: int,
        group: int,
        p: Params,
        cell_start: wp.array(dtype=wp.int32),
    ) -> wp.vec2i:
        """Sorted index range [lo, hi) of one group's particles (FLUID_GROUP, WALL_GROUP) in one
        row segment of the cells around cell c."""
        oy = row % wp.static(width) - wp.static(reach)
        oz = row / wp.static(width) - wp.static(reach)
        if wp.static(dim == 2):
            oz = 0
        cy = wrap_axis(c[1] + oy, p.cell_counts[1], py)
        cz = wrap_axis(c[2] + oz, p.cell_counts[2], pz)
        if cy < 0 or cz < 0:
            return wp.vec2i(0, 0)
        base = group * p.cell_count + p.cell_counts[0] * (cy + p.cell_counts[1] * cz)
        if wp.static(px != 0):
            cx = wrap_axis(c[0] + segment - wp.static(reach), p.cell_counts[0], 1)
            return wp.vec2i(cell_start[base + cx], cell_start[base + cx + 1])
        lo = wp.max(c[0] - wp.static(reach), 0)
        hi = wp.min(c[0] + wp.static(reach), p.cell_counts[0] - 1)
        return wp.vec2i(cell_start[base + lo], cell_start[base + hi + 1])

    @wp.func
    def particle_index(task: int, part: int, parts: int) -> int:
        """The particle of thread ``task`` in part ``part`` of ``parts`` launches that share a
        pass (host threads on the CPU; parts = 1 on a GPU): blocks of CHUNK particles dealt out
        in turn, so each part gets fluid and walls alike and no two write one cache line."""
        chunk = wp.static(CHUNK)
        return ((task / chunk) * parts + part) * chunk + task % chunk

    @wp.func
    def pair_vector(xi: vec, xj: vec, p: Params) -> vec:
        """x_ij = x_i - x_j, minimum image on periodic axes."""
        d = xi - xj
        if wp.static(px != 0):
            d[0] = d[0] - p.domain_size[0] * wp.round(d[0] / p.domain_size[0])
        if wp.static(py != 0):
            d[1] = d[1] - p.domain_size[1] * wp.round(d[1] / p.domain_size[1])
        if wp.static(pz != 0):
            d[2] = d[2] - p.domain_size[2] * wp.round(d[2] / p.domain_size[2])
        return d

    eos = make_eos(features)
    one_sided = features.one_sided_plates

    @wp.func
    def behind_mid_plane(normal: vec, offset: real, r: vec) -> bool:
        """Whether a point at x_w + r lies behind the mid-plane of wall particle w (``normal``,
        ``offset``: ``plate_normal``, ``plate_offset``), normal . r + offset < 0: on the side
        its back state (``rho_back``) serves. Never for a one-sided wall (normal 0, offset 0)."""
        return wp.dot(normal, r) + offset < real(0.0)

    @wp.func
    def neighbour_density(j: int, group: int, d: vec, s: State) -> real:
        """rho_j as a point at x_j + d sees it: with ``one_sided_plates`` a plate particle's
        back state where the point lies behind its mid-plane, else s.rho[j]."""
        rho = s.rho[j]
        if wp.static(one_sided):
            if group == WALL_GROUP:
                if behind_mid_plane(s.plate_normal[j], s.plate_offset[j], d):
                    rho = s.rho_back[j]
        return rho

    @wp.func
    def kernel_value(r: real, p: Params) -> real:
        return p.kernel_norm * shape(r * p.inverse_smoothing_length)

    @wp.func
    def kernel_gradient(d: vec, r: real, p: Params) -> vec:
        """grad_i W(x_ij) = dW/dr x_ij / r = x_ij kernel_norm / h^2 (dW/dq / q) (zero at r = 0)."""
        return d * (p.gradient_norm * gradient_shape(r * p.inverse_smoothing_length))

    return namespace(
        axis_cell,
        cell_coords,
        cell_index,
        neighbour_range,
        particle_index,
        pair_vector,
        kernel_value,
        kernel_gradient,
        behind_mid_plane,
        neighbour_density,
        eos.pressure,
        eos.density_of_pressure,
        eos.sound_speed,
        dim=dim,
        real=real,
        vec=vec,
        mat=mat,
        Params=Params,
        State=State,
        Scratch=scratch_struct(features),
        Tables=tables_struct(features),
        rows=rows,
        segments=segments,
        groups=groups,
    )


def namespace(*functions, **values) -> SimpleNamespace:
    """Warp functions (or kernels), each under its Python name, and other named values."""
    return SimpleNamespace(**{f.func.__name__: f for f in functions}, **values)


def sums_struct(features, name: str, fields: dict):
    """A pass's accumulator struct ({field: Warp type}), named per feature set."""
    return struct(f"{name}_{tag(features)}", fields)


def neighbour_sum(features, pair, Sums, first_group: int = 0):
    """The one walk over neighbours that every pair pass uses: a ``wp.func``
    ``(x, groups, sums, s, w, p) -> sums`` that calls ``pair(sums, j, group, d, r2, s, w, p)``
    for every particle j of the particle groups ``first_group`` .. ``groups - 1`` (groups 1:
    fluid only; 2: fluid and walls, FLUID_GROUP then WALL_GROUP; ``first_group`` 1, fixed when
    the walk is built: the walls alone) with r2 = |d|^2 < (2h)^2, d = x - x_j (minimum image),
    in sorted order (the same order every run). ``Sums`` is the pass's accumulator struct: it
    carries what the pair function reads of particle i and what it adds up. A pass states what it
    sums in ``pair``; how the cells are walked lives here only. (``first_group`` is a
    compile-time bound of the unrolled group loop: the walks that start at the fluid compile to
    the same code as before it existed.)
    """
    tk = toolkit(features)
    vec, State, Scratch, Params = tk.vec, tk.State, tk.Scratch, tk.Params
    first = int(first_group)

    @wp.func(inline=True)
    def walk(x: vec, groups: int, sums: Sums, s: State, w: Scratch, p: Params) -> Sums:
        c = tk.cell_coords(x, p)
        support2 = p.support_radius * p.support_radius
        for group in range(wp.static(first), wp.static(tk.groups)):
            if group >= groups:
                continue
            for row in range(wp.static(tk.rows)):
                for segment in range(wp.static(tk.segments)):
                    span = tk.neighbour_range(c, row, segment, group, p, w.cell_start)
                    for j in range(span[0], span[1]):
                        d = tk.pair_vector(x, s.x[j], p)
                        r2 = wp.dot(d, d)
                        if r2 >= support2:
                            continue  # (a ``continue``, not an ``if`` around the call: Warp
                            # would select the whole struct after the branch)
                        sums = pair(sums, j, group, d, r2, s, w, p)
        return sums

    return walk


def pair_pass(features, name: str, particle):
    """The kernel of a pair pass, named ``name``: one thread per particle, in ``parts``
    launches that share the pass (host threads on the CPU; 1 on a GPU), each calling
    ``particle(i, s, m, w, p, clock, counters)`` (a ``wp.func``: what the pass does for
    particle i) unless the step is idle (the clock at its target). Every pair pass has this
    signature, so the solver launches them alike."""
    tk = toolkit(features)
    State, Tables, Scratch, Params = tk.State, tk.Tables, tk.Scratch, tk.Params
    distributed = features.distributed  # an MPI rank: deep halo copies skipped
    slot = HALO_PASSES.index(name)

    def kernel(
        s: State,
        m: Tables,
        w: Scratch,
        p: Params,
        clock: Clock,
        counters: Counters,
        part: int,
        parts: int,
    ):
        i = tk.particle_index(wp.tid(), part, parts)
        if i >= s.x.shape[0] or clock[TIME] >= clock[TARGET]:
            return  # past the array, or an idle step (the clock has reached its target)
        if wp.static(distributed):  # a copy deeper than any reader of this pass's result
            if wp.int32(s.halo[i]) > p.halo_levels[wp.static(slot)]:
                return
        particle(i, s, m, w, p, clock, counters)

    kernel.__name__ = kernel.__qualname__ = name
    return wp.kernel(kernel, module="unique", enable_backward=False)
