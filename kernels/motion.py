"""Prescribed rigid motions evaluated from the time (``warpsph/motions.py`` has the host copy):

  x(t) = c + d(t) + R(theta(t)) (x0 - c),    v(t) = d'(t) + theta'(t) k x R(theta(t)) (x0 - c)

x0 the particle's shape position (``Tables.wall_rest``, by id), c the rotation centre, k the
unit axis (z in 2D), R the rotation by theta (Rodrigues in 3D). Sinusoid (``Oscillate``,
``Rotate``): d = A s(t), theta = Theta s(t), s(t) = r(tau) sin(2 pi f tau + phase) with
tau = min(max(t, start), end) - start and the ramp r = min(tau/T_r, 1) (linear) or
(1 - cos(pi min(tau/T_r, 1)))/2 (half-cosine); s' = 0 outside [start, end). Table
(``Tabulated``): d, theta interpolated linearly between rows, held outside the table; the velocity
is the slope of the segment holding t (the exact derivative of the positions the particles get).
Time and the sinusoid's phase are float64, the placement in the scene's precision.
"""

import math

import warp as wp

from .common import toolkit

TWO_PI = wp.constant(wp.float64(2.0 * math.pi))
PI = wp.constant(wp.float64(math.pi))


def make_motion_functions(features):
    """``place(b, t, x0, m) -> (x, v)`` and ``acceleration(b, t, x0, m) -> a`` of a particle of
    body b (motion_kind > 0) at time t."""
    tk = toolkit(features)
    real, vec = tk.real, tk.vec
    Tables = tk.Tables
    oscillating = features.oscillating_walls
    tabulated = features.tabulated_walls
    rotating = features.rotating_walls
    moment = wp.types.vector(length=3, dtype=real)
    zero, one, half = wp.float64(0.0), wp.float64(1.0), wp.float64(0.5)

    @wp.func
    def ramp_factor(b: int, tau: wp.float64, m: Tables):
        """(r, dr/dt, d^2r/dt^2) of body b's amplitude ramp at tau = t - start (1, 0, 0 without
        one; a linear ramp's second derivative is 0)."""
        r = one
        dr = zero
        ddr = zero
        ramp = m.motion_ramp[b]
        if ramp > zero:
            u = wp.min(tau / ramp, one)
            if m.motion_ramp_shape[b] == 0:
                r = u
                if u < one:
                    dr = one / ramp
            else:
                r = half * (one - wp.cos(PI * u))
                if u < one:
                    dr = half * PI / ramp * wp.sin(PI * u)
                    ddr = half * PI * PI / (ramp * ramp) * wp.cos(PI * u)
        return r, dr, ddr

    @wp.func
    def sinusoid(b: int, t: wp.float64, m: Tables):
        """(s, ds/dt) of body b's ramped sinusoid at t."""
        window = m.motion_window[b]
        tau = wp.min(wp.max(t, window[0]), window[1]) - window[0]
        w = TWO_PI * m.motion_frequency[b]
        arg = w * tau + m.motion_phase[b]
        r, dr, ddr = ramp_factor(b, tau, m)
        s = r * wp.sin(arg)
        ds = dr * wp.sin(arg) + r * w * wp.cos(arg)
        if t < window[0] or t >= window[1]:
            ds = zero
        return s, ds

    @wp.func
    def table(b: int, t: wp.float64, m: Tables):
        """(d, theta, d', theta') of body b's table at t: linear between rows, held outside."""
        first = m.motion_first[b]
        last = first + m.motion_rows[b] - 1
        lo = first
        hi = last - 1
        while lo < hi:  # the last row k in [first, last - 1] with t_k <= t (else first)
            mid = (lo + hi + 1) // 2
            if m.motion_row_time[mid] <= t:
                lo = mid
            else:
                hi = mid - 1
        t0 = m.motion_row_time[lo]
        t1 = m.motion_row_time[lo + 1]
        u = (wp.min(wp.max(t, t0), t1) - t0) / (t1 - t0)
        step = m.motion_row_offset[lo + 1] - m.motion_row_offset[lo]
        turn = m.motion_row_angle[lo + 1] - m.motion_row_angle[lo]
        d = m.motion_row_offset[lo] + step * real(u)
        angle = m.motion_row_angle[lo] + turn * u
        v = vec()
        omega = zero
        if t >= m.motion_row_time[first] and t < m.motion_row_time[last]:
            v = step * real(one / (t1 - t0))
            omega = turn / (t1 - t0)
        return d, angle, v, omega

    @wp.func
    def rotate_2d(r: vec, k: moment, angle: real) -> vec:
        c = wp.cos(angle)
        s = wp.sin(angle)
        return vec(c * r[0] - s * r[1], s * r[0] + c * r[1])

    @wp.func
    def spin_2d(k: moment, r: vec) -> vec:
        """k x r with k = z."""
        return vec(-r[1], r[0])

    @wp.func
    def rotate_3d(r: vec, k: moment, angle: real) -> vec:
        """Rodrigues: r cos + (k x r) sin + k (k . r)(1 - cos)."""
        axis = vec(k[0], k[1], k[2])
        c = wp.cos(angle)
        return (
            r * c + wp.cross(axis, r) * wp.sin(angle) + axis * (wp.dot(axis, r) * (real(1.0) - c))
        )

    @wp.func
    def spin_3d(k: moment, r: vec) -> vec:
        return wp.cross(vec(k[0], k[1], k[2]), r)

    rotate = rotate_2d if tk.dim == 2 else rotate_3d
    spin = spin_2d if tk.dim == 2 else spin_3d

    @wp.func
    def place(b: int, t: wp.float64, x0: vec, m: Tables):
        """(x, v) at time t of the particle of body b whose shape position is x0."""
        kind = m.motion_kind[b]
        d = vec()
        v = vec()
        angle = zero
        omega = zero
        if wp.static(oscillating):
            if kind == 1:
                s, ds = sinusoid(b, t, m)
                d = m.motion_amplitude[b] * real(s)
                v = m.motion_amplitude[b] * real(ds)
                angle = m.motion_angle_amplitude[b] * s
                omega = m.motion_angle_amplitude[b] * ds
        if wp.static(tabulated):
            if kind == 2:
                d, angle, v, omega = table(b, t, m)
        x = x0 + d
        if wp.static(rotating):
            c = m.motion_centre[b]
            k = m.motion_axis[b]
            r = rotate(x0 - c, k, real(angle))
            x = c + d + r
            v = v + spin(k, r) * real(omega)
        return x, v

    @wp.func
    def sinusoid_second(b: int, t: wp.float64, m: Tables) -> wp.float64:
        """d^2 s/dt^2 of body b's ramped sinusoid (0 outside [start, end); the ramp's ends,
        where a linear ramp's slope jumps, count as smooth)."""
        window = m.motion_window[b]
        if t < window[0] or t >= window[1]:
            return zero
        tau = t - window[0]
        w = TWO_PI * m.motion_frequency[b]
        arg = w * tau + m.motion_phase[b]
        r, dr, ddr = ramp_factor(b, tau, m)
        return ddr * wp.sin(arg) + wp.float64(2.0) * dr * w * wp.cos(arg) - r * w * w * wp.sin(arg)

    @wp.func
    def acceleration(b: int, t: wp.float64, x0: vec, m: Tables) -> vec:
        """a_w = d'' + theta'' k x r + theta'^2 k x (k x r), r = R(theta)(x0 - c), of the
        particle of body b at shape position x0 (zero for a table: constant between rows)."""
        a = vec()
        if wp.static(oscillating):
            if m.motion_kind[b] == 1:
                s, ds = sinusoid(b, t, m)
                dds = sinusoid_second(b, t, m)
                a = m.motion_amplitude[b] * real(dds)
                if wp.static(rotating):
                    k = m.motion_axis[b]
                    theta = m.motion_angle_amplitude[b] * s
                    omega = real(m.motion_angle_amplitude[b] * ds)
                    alpha = real(m.motion_angle_amplitude[b] * dds)
                    r = rotate(x0 - m.motion_centre[b], k, real(theta))
                    a = a + spin(k, r) * alpha + spin(k, spin(k, r)) * (omega * omega)
        if wp.static(tabulated and rotating):
            if m.motion_kind[b] == 2:  # the centripetal part (theta' constant between rows)
                unused_d, turn, unused_v, rate = table(b, t, m)
                k = m.motion_axis[b]
                r = rotate(x0 - m.motion_centre[b], k, real(turn))
                a = spin(k, spin(k, r)) * real(rate * rate)
        return a

    return place, acceleration
