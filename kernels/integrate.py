"""Kick-drift-kick time integration, prescribed wall motion, and the on-device clock.

Stormer-Verlet with the density as a drifted coordinate (a^n from the interaction pass at x^n):
  v^{n+1/2} = v^n + dt/2 a^n,  x^{n+1} = x^n + dt v^{n+1/2}            (advance)
  rho^{n+1} from the density pass at x^{n+1} with v^{n+1/2}           (density.py)
  a^{n+1} from the interaction pass at x^{n+1}, rho^{n+1}, v^{n+1/2}  (momentum.py)
  v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}                                   (finish)
Updating rho with the half-step velocity makes the acoustic sub-system a leapfrog (stable for
omega dt < 2); updating v and rho from the same evaluation would be an explicit Euler scheme for
sound waves, which grows without bound.
dt^{n+1} = min(C min_i dt_i, dt_viscous, t_target - t^{n+1}); it lives in a device array, so a
captured graph stays valid while it changes, and output times are hit exactly. Reductions run
in fixed slots: slot b of ``finish`` takes particles b, b + B, b + 2B, ... (B slots: 1 on the
CPU, one per 32 particles on a GPU, so neighbouring threads read neighbouring particles), a GPU
then folds the B slots the same way, 32 into one, until ``fold_count`` are left, and one thread
reduces those: no float atomics, the same order every run.
"""

import warp as wp

from .common import toolkit
from .types import (
    DT,
    DT_STABLE,
    FLUID,
    HALT_DENSITY,
    HALT_LOST,
    HALT_NONFINITE,
    HALT_TIMESTEP,
    HALT_WALL_GAP,
    HALTED,
    HIT_TARGET,
    LOST,
    NEXT_SAMPLE,
    SAMPLE_DUE,
    SERIES_ROWS,
    STAT_LOST,
    STAT_MAX_DENSITY_DEVIATION,
    STAT_MAX_SPEED,
    STAT_MIN_DT,
    STAT_MIN_WALL_GAP,
    STAT_NONFINITE,
    STAT_WORST_INDEX,
    STAT_WORST_VALUE,
    STEP,
    TARGET,
    TIME,
    scratch_struct,
    state_struct,
)


def make_integration_kernels(features):
    tk = toolkit(features)
    real, vec = tk.real, tk.vec
    dim = tk.dim
    State = state_struct(features)
    Scratch = scratch_struct(features)
    Params = tk.Params
    moving = features.moving_walls
    forces = features.force_bodies
    probes = features.probes
    walls = features.walls
    torque_columns = 1 if dim == 2 else 3
    moment = wp.types.vector(length=3, dtype=real)
    px, py, pz = (bool(features.periodic[k]) if k < dim else False for k in range(3))

    @wp.func
    def wall_velocity(b: int, t: wp.float64, w: Scratch) -> vec:
        window = w.body_window[b]
        if t >= window[0] and t < window[1]:
            return w.body_velocity[b]
        return vec()

    @wp.kernel(module="unique", enable_backward=False)
    def advance(s: State, w: Scratch, p: Params, clock: wp.array(dtype=wp.float64)):
        """First half kick and drift of fluid particles; prescribed motion of walls."""
        i = wp.tid()
        t = clock[TIME]
        if t >= clock[TARGET]:
            return
        dt = real(clock[DT])
        b = s.body[i]
        if b == LOST:
            return
        x = s.x[i]
        if b == FLUID:
            v = s.v[i] + s.a[i] * (real(0.5) * dt)
            s.v[i] = v
            x = x + v * dt
        else:
            if wp.static(moving):
                x = x + wall_velocity(b, t, w) * dt
                s.v[i] = wall_velocity(b, t + clock[DT], w)
            else:
                return
        if wp.static(px):
            x[0] = x[0] - p.domain_size[0] * wp.floor((x[0] - p.domain_lo[0]) / p.domain_size[0])
        if wp.static(py):
            x[1] = x[1] - p.domain_size[1] * wp.floor((x[1] - p.domain_lo[1]) / p.domain_size[1])
        if wp.static(pz):
            x[2] = x[2] - p.domain_size[2] * wp.floor((x[2] - p.domain_lo[2]) / p.domain_size[2])
        s.x[i] = x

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

    @wp.kernel(module="unique", enable_backward=False)
    def finish(s: State, w: Scratch, p: Params, clock: wp.array(dtype=wp.float64)):
        """Second half kick; per-slot minimum step, maxima, counts and structure forces."""
        block = wp.tid()
        if clock[TIME] >= clock[TARGET]:
            return
        dt = real(clock[DT])
        min_dt = real(1.0e30)
        max_speed = real(0.0)
        max_deviation = real(0.0)
        nonfinite = int(0)
        lost = int(0)
        worst = int(-1)
        min_gap = real(1.0e30)
        gap_index = int(-1)
        if wp.static(forces):
            for f in range(p.force_body_count):
                w.block_force[block * p.force_body_count + f] = vec()
                w.block_torque[block * p.force_body_count + f] = moment()
        for i in range(block, s.x.shape[0], p.block_count):
            b = s.body[i]
            if b == LOST:
                lost += 1
                if not wp.isfinite(wp.length(s.x[i])):
                    if nonfinite == 0:
                        worst = i
                    nonfinite += 1  # went non-finite and was flagged by the grid: not "lost"
            elif b == FLUID:
                v = s.v[i] + s.a[i] * (real(0.5) * dt)
                s.v[i] = v
                rho = s.rho[i]
                speed = wp.length(v)
                if not (wp.isfinite(speed) and wp.isfinite(rho) and wp.isfinite(s.x[i][0])):
                    if nonfinite == 0:
                        worst = i
                    nonfinite += 1
                else:
                    max_speed = wp.max(max_speed, speed)
                    deviation = wp.abs(rho / p.rest_density - real(1.0))
                    if deviation > max_deviation and nonfinite == 0:
                        worst = i
                    max_deviation = wp.max(max_deviation, deviation)
                    min_dt = wp.min(min_dt, w.dt_local[i])
                    if wp.static(walls):
                        if w.wall_gap[i] < min_gap:
                            min_gap = w.wall_gap[i]
                            gap_index = i
            else:
                if wp.static(forces):
                    slot = w.body_force_slot[b]
                    if slot >= 0:
                        k = block * p.force_body_count + slot
                        pair_force = w.force[i]
                        w.block_force[k] = w.block_force[k] + pair_force
                        arm = s.x[i] - w.body_origin[b]
                        w.block_torque[k] = w.block_torque[k] + torque(arm, pair_force)
        store_slot(
            w, block, min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index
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
    def reduce_slots(w: Scratch, first: int, count: int, stride: int):
        """Slots first, first + stride, ... < count combined: min step, max speed, max density
        deviation, its (or the first non-finite) particle, non-finite and lost counts, min wall
        gap and its particle."""
        min_dt = real(1.0e30)
        max_speed = real(0.0)
        max_deviation = real(0.0)
        nonfinite = int(0)
        lost = int(0)
        worst = int(-1)
        first_nonfinite = int(-1)
        min_gap = real(1.0e30)
        gap_index = int(-1)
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
    def fold(w: Scratch, p: Params, clock: wp.array(dtype=wp.float64), count: int, slots: int):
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

    @wp.func
    def choose_step(clock: wp.array(dtype=wp.float64), counters: wp.array(dtype=wp.int32)):
        remaining = clock[TARGET] - clock[TIME]
        stable = clock[DT_STABLE]
        if remaining <= stable:
            clock[DT] = wp.max(remaining, wp.float64(0.0))
            counters[HIT_TARGET] = 1
        else:
            clock[DT] = stable
            counters[HIT_TARGET] = 0

    @wp.kernel(module="unique", enable_backward=False)
    def advance_clock(
        w: Scratch,
        p: Params,
        clock: wp.array(dtype=wp.float64),
        counters: wp.array(dtype=wp.int32),
        stats: wp.array(dtype=wp.float64),
    ):
        """One thread: t += dt, reduce the blocks, record the force row, run the health monitor
        (halt past a bound, naming the particle and the value), choose the next dt."""
        t = clock[TIME]
        target = clock[TARGET]
        if t >= target:
            return
        dt = clock[DT]
        t_new = t + dt
        if counters[HIT_TARGET] != 0:
            t_new = target
        if dt > wp.float64(0.0):
            counters[STEP] = counters[STEP] + 1
        slots = wp.min(p.block_count, p.fold_count)
        min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index = reduce_slots(
            w, 0, slots, 1
        )
        if wp.static(forces):
            row = counters[SERIES_ROWS]
            if row < p.series_capacity:
                w.series_time[row] = t_new
                width = wp.static(dim + torque_columns)
                for f in range(p.force_body_count):
                    total, turning = sum_forces(w, p, f, 0, slots, 1)
                    column = (row * p.force_body_count + f) * width
                    for a in range(wp.static(dim)):
                        w.series_force[column + a] = wp.float64(total[a])
                    for a in range(wp.static(torque_columns)):
                        w.series_force[column + dim + a] = wp.float64(
                            turning[a + wp.static(3 - torque_columns)]
                        )
                counters[SERIES_ROWS] = row + 1
        if wp.static(probes):
            if t_new >= clock[NEXT_SAMPLE]:
                counters[SAMPLE_DUE] = 1
        stats[STAT_MAX_SPEED] = wp.float64(max_speed)
        stats[STAT_MAX_DENSITY_DEVIATION] = wp.float64(max_deviation)
        stats[STAT_MIN_DT] = wp.float64(min_dt)
        stats[STAT_NONFINITE] = wp.float64(nonfinite)
        stats[STAT_LOST] = wp.float64(lost)
        stats[STAT_MIN_WALL_GAP] = wp.float64(min_gap)
        stable = wp.min(wp.float64(p.cfl) * wp.float64(min_dt), p.dt_viscous)
        clock[TIME] = t_new
        clock[DT_STABLE] = stable
        reason = int(0)
        index = int(-1)
        value = wp.float64(0.0)
        if nonfinite > 0:
            reason = HALT_NONFINITE
            index = worst
            value = wp.float64(nonfinite)
        elif max_deviation > p.monitor_density_deviation:
            reason = HALT_DENSITY
            index = worst
            value = wp.float64(max_deviation)
        elif min_gap < p.monitor_wall_gap:
            reason = HALT_WALL_GAP
            index = gap_index
            value = wp.float64(min_gap)
        elif lost > p.monitor_lost:
            reason = HALT_LOST
            value = wp.float64(lost)
        elif stable < p.monitor_dt_floor:
            reason = HALT_TIMESTEP
            value = stable
        if reason != 0:
            counters[HALTED] = reason
            stats[STAT_WORST_INDEX] = wp.float64(index)
            stats[STAT_WORST_VALUE] = value
            clock[TARGET] = t_new
        choose_step(clock, counters)

    @wp.kernel(module="unique", enable_backward=False)
    def set_target(
        clock: wp.array(dtype=wp.float64), counters: wp.array(dtype=wp.int32), target: wp.float64
    ):
        """Host-side (outside the graph): aim at the next output time."""
        clock[TARGET] = target
        choose_step(clock, counters)

    return advance, finish, fold, advance_clock, set_target
