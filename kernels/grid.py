"""Sorted cell grid: cell keys, radix sort (done by the caller), reorder into cell order, ranges.

Fluid and wall particles are keyed apart: key = cell for fluid, cells + cell for walls (when the
scene has walls), and 2 cells (or cells) for particles that left the domain. After the sort the
fluid particles of consecutive cells form one contiguous range and the wall particles another,
so a pass that needs only fluid neighbours (the wall pass, probes, structure forces) never visits
wall particles, and no pair loop reads a neighbour's body to tell the two apart.
"""

import linecache

import warp as wp

from .common import toolkit
from .types import FLUID, LOST, state_fields, tag


def gather_kernel(features, State, Scratch):
    """``reorder(src, dst, w)``: dst.f[i] = src.f[w.sort_index[i]] for every array f of the
    state (``types.STATE``), generated from that table so that a new state array is reordered
    without another line here. The kernel's source is written out and registered with
    ``linecache`` (Warp reads a kernel's source to translate it)."""
    names = list(state_fields(features))
    lines = [
        "def reorder(src: State, dst: State, w: Scratch):",
        '    """dst[i] = src[sorted_index[i]] for every state array (gather)."""',
        "    i = wp.tid()",
        "    j = w.sort_index[i]",
        *(f"    dst.{name}[i] = src.{name}[j]" for name in names),
    ]
    source = "\n".join(lines) + "\n"
    filename = f"<warpsph reorder {tag(features)}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    namespace = {"wp": wp, "State": State, "Scratch": Scratch}
    exec(compile(source, filename, "exec"), namespace)
    return wp.kernel(namespace["reorder"], module="unique", enable_backward=False)


def make_grid_kernels(features):
    tk = toolkit(features)
    State, Scratch, Params = tk.State, tk.Scratch, tk.Params
    dim = tk.dim
    walls = features.walls
    distributed = features.distributed  # an MPI rank: (cell, id) keys (warpsph.distributed)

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
        """Key each particle by its group and cell; particles outside the domain become LOST."""
        i = wp.tid()
        w.sort_index[i] = i
        b = s.body[i]
        if b != LOST and not inside(s.x[i], p):
            s.body[i] = LOST
            b = LOST
        key = p.key_count
        if b != LOST:
            key = tk.cell_index(tk.cell_coords(s.x[i], p), p)
            if wp.static(walls):
                if b != FLUID:
                    key += p.cell_count
        w.sort_keys[i] = key
        if wp.static(distributed):  # (cell, id) order whatever the input order
            w.sort_keys_wide[i] = (wp.int64(key) << wp.int64(p.id_bits)) | wp.int64(s.id[i])

    @wp.kernel(module="unique", enable_backward=False)
    def narrow_keys(w: Scratch, p: Params):
        """The sorted grid keys from the wide ones (an MPI rank: the cell table reads them)."""
        i = wp.tid()
        if wp.static(distributed):
            w.sort_keys[i] = wp.int32(w.sort_keys_wide[i] >> wp.int64(p.id_bits))

    reorder = gather_kernel(features, State, Scratch)

    @wp.kernel(module="unique", enable_backward=False)
    def cell_ranges(w: Scratch, particle_count: int, key_count: int):
        """cell_start[k] = first sorted index with key >= k, for every k in [0, keys]: one thread
        per particle fills the keys since its predecessor's (linear work: the CPU's choice)."""
        i = wp.tid()
        key = w.sort_keys[i]
        previous = int(-1)
        if i > 0:
            previous = w.sort_keys[i - 1]
        for c in range(previous + 1, key + 1):
            w.cell_start[c] = i
        if i == particle_count - 1:
            for c in range(key + 1, key_count + 1):
                w.cell_start[c] = particle_count

    @wp.kernel(module="unique", enable_backward=False)
    def count_keys(w: Scratch):
        """cell_start[k] += 1 for each particle of key k: with cell_start zeroed before and an
        exclusive scan after, the same table as ``cell_ranges`` (the GPU's choice; integer
        atomics, so the counts, and the table, are exact and the same every run)."""
        wp.atomic_add(w.cell_start, w.sort_keys[wp.tid()], 1)

    if distributed:
        return cell_keys, reorder, cell_ranges, count_keys, narrow_keys
    return cell_keys, reorder, cell_ranges, count_keys
