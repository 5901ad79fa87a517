"""Reductions of a step in fixed slots: no float atomics, the same order every run.

Slot b of ``finish`` (integrate.py) takes particles b, b + B, b + 2B, ... (B slots: 1 on the CPU,
one per 32 particles on a GPU, so neighbouring threads read neighbouring particles); a GPU then
folds the B slots the same way, 32 into one (``fold``), until ``fold_count`` are left, and the
one-thread clock kernel (clock.py) reduces those. A slot holds the min stable step, max speed,
max density deviation and its particle, non-finite and lost counts, the min fluid-wall gap and
its particle, and per recorded body the force [N] and torque [N m].
"""

import functools

import warp as wp

from .common import namespace, toolkit
from .types import TARGET, TIME, Clock


@functools.cache
def reduction_functions(features):
    """The slot functions (store, combine, forces, torque) and the GPU's ``fold`` kernel."""
    tk = toolkit(features)
    real, vec = tk.real, tk.vec
    dim = tk.dim
    Scratch, Params = tk.Scratch, tk.Params
    forces = features.force_bodies
    moment = wp.types.vector(length=3, dtype=real)

    @wp.func
    def torque(arm: vec, f: vec) -> moment:
        """arm x f (only the z component in 2D)."""
        if wp.static(dim == 2):
            return moment(real(0.0), real(0.0), arm[0] * f[1] - arm[1] * f[0])
        return moment(
            arm[1] * f[2] - arm[2] * f[1],
            arm[2] * f[0] - arm[0] * f[2],
            arm[0] * f[1] - arm[1] * f[0],
        )

    @wp.func
    def store_slot(
        w: Scratch,
        slot: int,
        min_dt: real,
        max_speed: real,
        max_deviation: real,
        worst: int,
        nonfinite: int,
        lost: int,
        min_gap: real,
        gap_index: int,
    ):
        """Write one reduction slot (what ``reduce_slots`` reads)."""
        w.block_min_dt[slot] = min_dt
        w.block_max_speed[slot] = max_speed
        w.block_max_density_deviation[slot] = max_deviation
        w.block_nonfinite[slot] = nonfinite
        w.block_lost[slot] = lost
        w.block_worst_index[slot] = worst
        w.block_min_gap[slot] = min_gap
        w.block_gap_index[slot] = gap_index

    @wp.func
    def sum_forces(w: Scratch, p: Params, body: int, first: int, count: int, stride: int):
        """Force and torque on recorded body ``body``, summed over slots first, first + stride..."""
        total = vec()
        turning = moment()
        for k in range(first, count, stride):
            total = total + w.block_force[k * p.force_body_count + body]
            turning = turning + w.block_torque[k * p.force_body_count + body]
        return total, turning

    @wp.func
    def empty_slot():
        """A slot before any particle: min step, max speed, max deviation, worst particle,
        non-finite and lost counts, min wall gap, its particle (the identities of min, max and
        sum; -1: no particle)."""
        return real(1.0e30), real(0.0), real(0.0), int(-1), int(0), int(0), real(1.0e30), int(-1)

    @wp.func
    def reduce_slots(w: Scratch, first: int, count: int, stride: int):
        """Slots first, first + stride, ... < count combined: min step, max speed, max density
        deviation, its (or the first non-finite) particle, non-finite and lost counts, min wall
        gap and its particle."""
        min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index = empty_slot()
        first_nonfinite = int(-1)
        for k in range(first, count, stride):
            min_dt = wp.min(min_dt, w.block_min_dt[k])
            max_speed = wp.max(max_speed, w.block_max_speed[k])
            if w.block_max_density_deviation[k] > max_deviation:
                worst = w.block_worst_index[k]
            max_deviation = wp.max(max_deviation, w.block_max_density_deviation[k])
            if w.block_nonfinite[k] > 0 and first_nonfinite < 0:
                first_nonfinite = w.block_worst_index[k]
            nonfinite += w.block_nonfinite[k]
            lost += w.block_lost[k]
            if w.block_min_gap[k] < min_gap:
                min_gap = w.block_min_gap[k]
                gap_index = w.block_gap_index[k]
        if nonfinite > 0:
            worst = first_nonfinite
        return min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index

    @wp.kernel(module="unique", enable_backward=False)
    def fold(w: Scratch, p: Params, clock: Clock, count: int, slots: int):
        """GPU only: slot t (< slots) takes over slots t, t + slots, ... < count, in place."""
        t = wp.tid()
        if clock[TIME] >= clock[TARGET]:
            return
        min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index = reduce_slots(
            w, t, count, slots
        )
        if wp.static(forces):
            for f in range(p.force_body_count):
                total, turning = sum_forces(w, p, f, t, count, slots)
                w.block_force[t * p.force_body_count + f] = total
                w.block_torque[t * p.force_body_count + f] = turning
        store_slot(
            w, t, min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index
        )

    @wp.kernel(module="unique", enable_backward=False)
    def read_slots(w: Scratch, slots: int, out: wp.array(dtype=wp.float64)):
        """An MPI rank (warpsph.distributed): the first ``slots`` slots into one buffer, field
        by field (SLOT_FIELDS order; indices and counts exact in float64), for one transfer."""
        t = wp.tid()
        out[0 * slots + t] = wp.float64(w.block_min_dt[t])
        out[1 * slots + t] = wp.float64(w.block_max_speed[t])
        out[2 * slots + t] = wp.float64(w.block_max_density_deviation[t])
        out[3 * slots + t] = wp.float64(w.block_nonfinite[t])
        out[4 * slots + t] = wp.float64(w.block_lost[t])
        out[5 * slots + t] = wp.float64(w.block_worst_index[t])
        out[6 * slots + t] = wp.float64(w.block_min_gap[t])
        out[7 * slots + t] = wp.float64(w.block_gap_index[t])

    @wp.kernel(module="unique", enable_backward=False)
    def write_slots(w: Scratch, values: wp.array(dtype=wp.float64)):
        """An MPI rank: slot 0 takes values[0:8] (the slots reduced over ranks), every other
        slot values[8:16] (neutral), SLOT_FIELDS order."""
        t = wp.tid()
        k = wp.where(t == 0, 0, 8)
        store_slot(
            w,
            t,
            real(values[k + 0]),
            real(values[k + 1]),
            real(values[k + 2]),
            int(values[k + 5]),
            int(values[k + 3]),
            int(values[k + 4]),
            real(values[k + 6]),
            int(values[k + 7]),
        )

    return namespace(
        torque,
        empty_slot,
        store_slot,
        sum_forces,
        reduce_slots,
        fold,
        read_slots,
        write_slots,
        moment=moment,
    )
