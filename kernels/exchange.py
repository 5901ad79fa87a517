"""Row moves of the MPI exchange on the device (warpsph.distributed): gather the rows a rank
sends, scatter the rows it receives into their slots. Generic over the array's dtype (one
overload per State field's type, compiled when a distributed run uses them); no arithmetic, so
the moved values are the bits that were there."""

from typing import Any

import warp as wp


@wp.kernel
def gather_rows(
    source: wp.array(dtype=Any), index: wp.array(dtype=wp.int32), out: wp.array(dtype=Any)
):
    """out[i] = source[index[i]]."""
    i = wp.tid()
    out[i] = source[index[i]]


@wp.kernel
def scatter_rows(
    rows: wp.array(dtype=Any), index: wp.array(dtype=wp.int32), target: wp.array(dtype=Any)
):
    """target[index[i]] = rows[i] (the indices distinct)."""
    i = wp.tid()
    target[index[i]] = rows[i]


@wp.func
def slab_gap(c: wp.float64, lo: wp.float64, hi: wp.float64, period: wp.float64) -> wp.float64:
    """Distance of coordinate c from the slab [lo, hi] (0 inside), periodic images too [m]."""
    gap = wp.max(wp.max(lo - c, c - hi), wp.float64(0.0))
    if period > wp.float64(0.0):
        for k in range(2):
            s = c + period * wp.float64(2 * k - 1)
            gap = wp.min(gap, wp.max(wp.max(lo - s, s - hi), wp.float64(0.0)))
    return gap


@wp.kernel
def classify_slots(
    coordinate: wp.array(dtype=wp.float64),
    halo: wp.array(dtype=wp.uint8),
    body: wp.array(dtype=wp.int32),
    bounds: wp.array(dtype=wp.float64),
    targets: int,
    own_lo: wp.float64,
    own_hi: wp.float64,
    width: wp.float64,
    period: wp.float64,
    lost: int,
    interesting: wp.array(dtype=wp.int32),
    sends: wp.array(dtype=wp.uint32),
    fate: wp.array(dtype=wp.uint8),
):
    """Each slot's part in the exchange (warpsph.distributed, ``DistributedSolver._plan``):
    ``sends`` bit t set when an owned particle lies within ``width`` of target slab t (bounds
    2t, 2t + 1); ``fate`` 0 stays owned, 1 free (a copy, a free slot, or a particle that left
    and is no longer within ``width`` of this rank's slab, bounds 2 targets, 2 targets + 1),
    2 left but still near (kept as a copy); ``interesting`` 1 where either is not zero (the
    slots the host reads). Owned: own_lo <= c < own_hi (the outer ends infinite)."""
    i = wp.tid()
    mask = wp.uint32(0)
    f = wp.uint8(1)
    if halo[i] == wp.uint8(0) and body[i] != lost:
        c = coordinate[i]
        for t in range(targets):
            if slab_gap(c, bounds[2 * t], bounds[2 * t + 1], period) < width:
                mask = mask | (wp.uint32(1) << wp.uint32(t))
        f = wp.uint8(0)
        if c < own_lo or c >= own_hi:  # (left: another rank owns it now)
            f = wp.uint8(1)
            if slab_gap(c, bounds[2 * targets], bounds[2 * targets + 1], period) < width:
                f = wp.uint8(2)
    sends[i] = mask
    fate[i] = f
    interesting[i] = wp.where(mask != wp.uint32(0) or f != wp.uint8(0), 1, 0)


@wp.kernel
def compact_slots(
    interesting: wp.array(dtype=wp.int32),
    position: wp.array(dtype=wp.int32),
    out: wp.array(dtype=wp.int32),
    total: wp.array(dtype=wp.int32),
):
    """out[position[i]] = i where interesting (position: the exclusive scan); total[0] the
    count."""
    i = wp.tid()
    if interesting[i] != 0:
        out[position[i]] = i
    if i == interesting.shape[0] - 1:
        total[0] = position[i] + interesting[i]


@wp.kernel
def axis_coordinate(x: wp.array(dtype=Any), axis: int, out: wp.array(dtype=wp.float64)):
    """out[i] = x[i][axis] as float64 (the cuts' precision)."""
    i = wp.tid()
    out[i] = wp.float64(x[i][axis])


@wp.kernel
def pack_plan(
    compact: wp.array(dtype=wp.int32),
    sends: wp.array(dtype=wp.uint32),
    fate: wp.array(dtype=wp.uint8),
    coordinate: wp.array(dtype=wp.float64),
    out: wp.array(dtype=wp.float64),
):
    """Row t of the taking-part slots: (slot, send mask, fate, axis coordinate), for one
    transfer (slot indices, masks of up to 32 bits and flags exact in float64)."""
    t = wp.tid()
    i = compact[t]
    out[4 * t + 0] = wp.float64(i)
    out[4 * t + 1] = wp.float64(sends[i])
    out[4 * t + 2] = wp.float64(fate[i])
    out[4 * t + 3] = coordinate[i]
