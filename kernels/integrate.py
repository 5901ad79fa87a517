"""Kick-drift-kick time integration and prescribed wall motion.

Stormer-Verlet with the density as a drifted coordinate (a^n from the interaction pass at x^n):
  v^{n+1/2} = v^n + dt/2 a^n,  x^{n+1} = x^n + dt v^{n+1/2}            (advance)
  rho^{n+1} from the density pass at x^{n+1} with v^{n+1/2}           (density.py)
  a^{n+1} from the interaction pass at x^{n+1}, rho^{n+1}, v^{n+1/2}  (momentum.py)
  v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}                                   (finish)
Updating rho with the half-step velocity makes the acoustic sub-system a leapfrog (stable for
omega dt < 2); updating v and rho from the same evaluation would be an explicit Euler scheme for
sound waves, which grows without bound.
With particle shifting, ``finish`` also moves each fluid particle by
-A h |v^{n+1}| dt grad C_i, grad C_i from this step's density pass (``options.Shifting``), so a
step still ends on one consistent state (a restart from it is exact); with the transport
velocity, by dt^2/2 a~_i, the background-pressure acceleration of this step's density pass
(``options.TransportVelocity``).
``finish`` fuses the second half kick with the per-slot reductions of the step (reduce.py), so
the particles are read once; the clock, the health monitor and the force series are clock.py's.

Verlet scheme (``features.verlet``, ``options.TimeIntegration``): no ``advance``; one fused pair
pass (fused.py) leaves a^n and (d rho/dt)^n at state n, and ``finish`` takes the step with the dt
the clock holds (chosen from the previous pass), dt_{n-1} = clock[DT_PREV]:
  x^{n+1} = x^n + dt v^n + dt^2/2 a^n
  v^{n+1} = v^{n-1} + (dt_{n-1} + dt) a^n,   rho^{n+1} = rho^{n-1} + (dt_{n-1} + dt) (d rho/dt)^n
or, every ``verlet_correction_interval`` steps and after a zero-length step, the Euler step
v^{n+1} = v^n + dt a^n, rho^{n+1} = rho^n + dt (d rho/dt)^n; then the surface floor on rho^{n+1},
the shift, the previous values and the surface flag kept in the state; prescribed walls move.

Floating bodies (``features.floating_bodies``, rigid.py): ``advance`` places their particles
from the body state that ``advance_bodies`` has just moved to t + dt.

One rank of an MPI run (``features.distributed``, ``warpsph.distributed``): ``finish`` integrates
the halo copies of the neighbouring ranks' particles that the probes read (``halo`` within
``Params.halo_levels``; the deeper ones are replaced by the next exchange unread) and leaves all
copies out of the slots' statistics, lost counts and structure forces (their owners count them).

Prescribed wall motion: a ``Translate`` body drifts by its window's velocity, x += v(t) dt; an
``Oscillate``, ``Rotate`` or ``Tabulated`` body (``features.kinematic_walls``) is placed at
x(t + dt), v(t + dt) from its shape position (``motion.py``), so a restart continues exactly.
"""

import warp as wp

from .common import toolkit
from .motion import make_motion_functions
from .reduce import reduction_functions
from .rigid import make_rigid_functions
from .types import (
    DT,
    DT_PREV,
    FLOATING,
    FLUID,
    HALO_PASSES,
    LOST,
    STEP,
    TARGET,
    TIME,
    ZONE_FLUID,
    ZONE_INACTIVE,
    Clock,
    Counters,
)

FINISH_SLOT = HALO_PASSES.index("finish")


def make_integration_kernels(features):
    tk = toolkit(features)
    real, vec = tk.real, tk.vec
    State, Tables, Scratch, Params = tk.State, tk.Tables, tk.Scratch, tk.Params
    r = reduction_functions(features)
    empty_slot = r.empty_slot
    moving = features.moving_walls
    kinematic = features.kinematic_walls  # Oscillate, Rotate, Tabulated (motion.py)
    place = make_motion_functions(features)[0] if kinematic else None
    floating = features.floating_bodies  # placed from the body state (rigid.py)
    place_rigid = make_rigid_functions(features)[0] if floating else None
    forces = features.force_bodies
    walls = features.walls
    shifting = features.shifting
    transport = features.transport_velocity
    surface = features.free_surface
    verlet = features.verlet
    surface_floor = features.surface_pressure_floor
    px, py, pz = (bool(features.periodic[k]) if k < tk.dim else False for k in range(3))

    @wp.func
    def wall_velocity(b: int, t: wp.float64, m: Tables) -> vec:
        window = m.body_window[b]
        if t >= window[0] and t < window[1]:
            return m.body_velocity[b]
        return vec()

    @wp.func
    def wrap(x: vec, p: Params) -> vec:
        """x brought back into the domain along its periodic axes."""
        if wp.static(px):
            x[0] = x[0] - p.domain_size[0] * wp.floor((x[0] - p.domain_lo[0]) / p.domain_size[0])
        if wp.static(py):
            x[1] = x[1] - p.domain_size[1] * wp.floor((x[1] - p.domain_lo[1]) / p.domain_size[1])
        if wp.static(pz):
            x[2] = x[2] - p.domain_size[2] * wp.floor((x[2] - p.domain_lo[2]) / p.domain_size[2])
        return x

    @wp.kernel(module="unique", enable_backward=False)
    def advance(s: State, m: Tables, w: Scratch, p: Params, clock: Clock):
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
            if wp.static(floating):  # from X^{n+1}, q^{n+1} of advance_bodies (rigid.py)
                if m.motion_kind[b] == FLOATING:
                    x_body, v_body = place_rigid(b, m.wall_rest[s.id[i] - p.fluid_count], w, m)
                    s.v[i] = v_body
                    s.x[i] = wrap(x_body, p)
                    return
            if wp.static(kinematic):  # placed from t + dt, never accumulated (motion.py)
                if m.motion_kind[b] > 0:
                    x_wall, v_wall = place(
                        b, t + clock[DT], m.wall_rest[s.id[i] - p.fluid_count], m
                    )
                    s.v[i] = v_wall
                    s.x[i] = wrap(x_wall, p)
                    return
            if wp.static(moving):
                x = x + wall_velocity(b, t, m) * dt
                s.v[i] = wall_velocity(b, t + clock[DT], m)
            else:
                return
        s.x[i] = wrap(x, p)

    @wp.func
    def verlet_step(
        i: int, s: State, w: Scratch, p: Params, clock: Clock, counters: Counters
    ) -> vec:
        """The Verlet step of fluid particle i (the module docstring); returns v^{n+1}."""
        dt = real(clock[DT])
        a = s.a[i]
        v_now = s.v[i]
        rho_now = s.rho[i]
        span = dt + real(clock[DT_PREV])  # dt_{n-1} + dt_n
        v_base = s.v_prev[i]
        rho_base = s.rho_prev[i]
        if clock[DT_PREV] == wp.float64(0.0) or counters[STEP] % p.verlet_correction_interval == 0:
            span = dt  # the Euler step
            v_base = v_now
            rho_base = rho_now
        v = v_base + a * span
        rho = rho_base + w.density_rate[i] * span
        if wp.static(surface_floor):  # a free surface holds no tension (TensileControl)
            if w.free_surface[i] != wp.uint8(0):
                rho = wp.max(rho, p.surface_density)
        if wp.static(surface):
            s.surface_flag[i] = w.free_surface[i]
        s.v_prev[i] = v_now
        s.rho_prev[i] = rho_now
        s.v[i] = v
        s.rho[i] = rho
        s.x[i] = s.x[i] + v_now * dt + a * (real(0.5) * dt * dt)  # (finish wraps it)
        return v

    open_boundaries = features.open_boundaries
    distributed = features.distributed  # an MPI rank: halo copies (warpsph.distributed)

    @wp.func
    def free_slot(i: int, s: State) -> bool:
        """Whether slot i is a free slot of the open boundaries (not a lost particle)."""
        if wp.static(open_boundaries):
            return s.zone[i] == ZONE_INACTIVE
        return False

    @wp.kernel(module="unique", enable_backward=False)
    def finish(s: State, m: Tables, w: Scratch, p: Params, clock: Clock, counters: Counters):
        """Second half kick (Verlet: the step); per-slot minimum step, maxima, counts and
        structure forces."""
        block = wp.tid()
        if clock[TIME] >= clock[TARGET]:
            return
        dt = real(clock[DT])
        min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index = empty_slot()
        if wp.static(forces):
            for f in range(p.force_body_count):
                w.block_force[block * p.force_body_count + f] = vec()
                w.block_torque[block * p.force_body_count + f] = r.moment()
        for i in range(block, s.x.shape[0], p.block_count):
            b = s.body[i]
            counted = True  # (an MPI rank's halo copy: not counted, no force)
            if wp.static(distributed):
                counted = s.halo[i] == wp.uint8(0)
                if wp.int32(s.halo[i]) > p.halo_levels[wp.static(FINISH_SLOT)]:
                    continue  # (a copy whose end state no one reads: not integrated)
            if b == LOST:
                if counted:
                    if s.id[i] < p.fluid_count and not free_slot(i, s):  # (a wall: not lost)
                        lost += 1
                    if not wp.isfinite(wp.length(s.x[i])):
                        if nonfinite == 0:
                            worst = i
                        nonfinite += 1  # went non-finite, flagged by the grid: not "lost"
            elif b == FLUID:
                if wp.static(open_boundaries):  # a buffer particle: drifted only, no statistics
                    if s.zone[i] != ZONE_FLUID:
                        s.a[i] = vec()
                        continue
                if wp.static(verlet):
                    v = verlet_step(i, s, w, p, clock, counters)
                else:
                    v = s.v[i] + s.a[i] * (real(0.5) * dt)
                    s.v[i] = v
                rho = s.rho[i]
                speed = wp.length(v)
                if not (wp.isfinite(speed) and wp.isfinite(rho) and wp.isfinite(s.x[i][0])):
                    if counted:
                        if nonfinite == 0:
                            worst = i
                        nonfinite += 1
                else:
                    if counted:
                        max_speed = wp.max(max_speed, speed)
                        deviation = wp.abs(rho / p.rest_density - real(1.0))
                        if wp.static(surface):  # a particle alone carries no pressure to check
                            if w.free_surface[i] == wp.uint8(2):
                                deviation = real(0.0)
                        if deviation > max_deviation and nonfinite == 0:
                            worst = i
                        max_deviation = wp.max(max_deviation, deviation)
                        min_dt = wp.min(min_dt, w.dt_local[i])
                        if wp.static(walls):
                            if w.wall_gap[i] < min_gap:
                                min_gap = w.wall_gap[i]
                                gap_index = i
                    if wp.static(shifting):  # dr = -A h |v| dt grad C (options.Shifting)
                        s.x[i] = s.x[i] - w.shift[i] * (p.shifting_coefficient * speed * dt)
                    if wp.static(transport):  # dr = dt dv~ = dt^2/2 a~ (TransportVelocity)
                        s.x[i] = s.x[i] + w.transport[i] * (real(0.5) * dt * dt)
                if wp.static(verlet):  # drift and shift done: no advance wraps before the sort
                    s.x[i] = wrap(s.x[i], p)
            else:
                if wp.static(forces):
                    slot = m.body_force_slot[b]
                    if not counted:
                        slot = -1
                    if slot >= 0:
                        k = block * p.force_body_count + slot
                        pair_force = w.force[i]
                        w.block_force[k] = w.block_force[k] + pair_force
                        arm = s.x[i] - m.body_origin[b]
                        w.block_torque[k] = w.block_torque[k] + r.torque(arm, pair_force)
                if wp.static(verlet and moving):  # (after the force: state n's arm)
                    t = clock[TIME]
                    s.x[i] = wrap(s.x[i] + wall_velocity(b, t, m) * dt, p)
                    s.v[i] = wall_velocity(b, t + clock[DT], m)
                if wp.static(verlet and kinematic):
                    if m.motion_kind[b] > 0:
                        x0 = m.wall_rest[s.id[i] - p.fluid_count]
                        x_wall, v_wall = place(b, clock[TIME] + clock[DT], x0, m)
                        s.x[i] = wrap(x_wall, p)
                        s.v[i] = v_wall
        r.store_slot(
            w, block, min_dt, max_speed, max_deviation, worst, nonfinite, lost, min_gap, gap_index
        )

    if verlet:
        return (finish,)
    return advance, finish
