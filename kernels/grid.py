"""Sorted cell grid: cell keys, radix sort (done by the caller), reorder into cell order, ranges."""

import warp as wp

from .common import toolkit
from .types import LOST, scratch_struct, state_struct


def make_grid_kernels(features):
    tk = toolkit(features)
    State = state_struct(features)
    Scratch = scratch_struct(features)
    Params = tk.Params
    dim = tk.dim

    @wp.func
    def inside(x: tk.vec, p: Params) -> bool:
        """Whether x lies in the domain box (always true on periodic axes; false for NaN)."""
        ok = True
        for k in range(wp.static(dim)):
            if not (x[k] >= p.domain_lo[k] and x[k] <= p.domain_hi[k]):
                ok = False
        return ok

    @wp.kernel(module="unique", enable_backward=False)
    def cell_keys(s: State, w: Scratch, p: Params):
        """Key each particle by its cell; particles outside the domain become LOST (key = cells)."""
        i = wp.tid()
        w.sort_index[i] = i
        b = s.body[i]
        if b != LOST and not inside(s.x[i], p):
            s.body[i] = LOST
            b = LOST
        if b == LOST:
            w.sort_keys[i] = p.cell_count
        else:
            w.sort_keys[i] = tk.cell_index(tk.cell_coords(s.x[i], p), p)

    @wp.kernel(module="unique", enable_backward=False)
    def reorder(src: State, dst: State, w: Scratch):
        """dst[i] = src[sorted_index[i]] for every state array (gather)."""
        i = wp.tid()
        j = w.sort_index[i]
        dst.x[i] = src.x[j]
        dst.v[i] = src.v[j]
        dst.rho[i] = src.rho[j]
        dst.a[i] = src.a[j]
        dst.body[i] = src.body[j]
        dst.id[i] = src.id[j]

    @wp.kernel(module="unique", enable_backward=False)
    def cell_ranges(w: Scratch, particle_count: int, cell_count: int):
        """cell_start[c] = first sorted index with key >= c, for every c in [0, cells]."""
        i = wp.tid()
        key = w.sort_keys[i]
        previous = int(-1)
        if i > 0:
            previous = w.sort_keys[i - 1]
        for c in range(previous + 1, key + 1):
            w.cell_start[c] = i
        if i == particle_count - 1:
            for c in range(key + 1, cell_count + 1):
                w.cell_start[c] = particle_count

    return cell_keys, reorder, cell_ranges
