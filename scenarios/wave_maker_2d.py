"""Piston wave maker in a 2D flume: wave height and period at a gauge against linear theory.

Reference: the piston wave maker's transfer function (Biesel & Suquet 1951, "Les appareils
générateurs de houle en laboratoire", La Houille Blanche 6; Dean & Dalrymple 1991, "Water Wave
Mechanics for Engineers and Scientists", section 6.3, eq. 6.23):

  H / S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd),   omega^2 = g k tanh(kd)

for a piston of stroke S (x = S/2 sin(omega t)) in still water of depth d; the progressive wave
of height H and period T = 2 pi / omega it makes, once the evanescent modes near the paddle have
decayed (they fall off as exp(-k_1 x), k_1 d > pi/2: below 0.3 % at 2d).

Defaults: d = 0.3 m, T = 0.95 s (kd = 1.49, L = 1.26 m: intermediate depth), S = 0.02 m
(H = 0.0278 m, H/d = 0.093, steepness H/L = 0.022, Ursell number H L^2 / d^3 = 1.6: non-breaking
and close to linear; at second order the crest-to-trough height equals H). kd = 1.5 rather than 1
keeps the flume shorter: the measured window (4 periods at the gauge at 2d after a 2 T
half-cosine ramp of the stroke: no start-up transient) must end before the wave reflected by the
flume's end wall returns to the gauges. The group-speed estimate of that return
(``window``) allows a 4.2 m flume, but a 4.2 m run shows the first-harmonic height varying along
the gauges with period L/2 (+-5 %, a standing-wave pattern: reflected energy ahead of the group
front), so the flume is twice that, 8.4 m = 28 d, where the heights fall monotonically.

Five gauges, 2d to 4d from the paddle every d/2: the wave height is their mean. A piston driven
at first order also radiates a free second harmonic (Madsen 1971; Schaffer 1996), which beats
with the bound one over 2 pi / (k_2 - 2k) = 0.79 m here: the crest-to-trough height of a single
gauge varies along the flume by a few per cent; 0.6 m of gauges averages most of a beat. The
report also gives each gauge's first-harmonic height (least squares at 1/T, the linear part
Biesel predicts) and the slope of ln H along the gauges (damping).

The piston is a solid wall block ceil(2h/dx) particles thick moved by
``Oscillate`` (positions from t on the device, Adami wall velocity); water in front of it only.
"""

import math

import numpy as np

from warpsph import Box, Fluid, Oscillate, Scene, SolidBox, Tank, WaveGauge
from warpsph.metrics import Metric

G = 9.81
RAMP_PERIODS = 2.0
"""The stroke ramps up over this many periods (half-cosine): no start-up transient."""
WAVES = 4
"""Periods measured at a gauge (the window, see ``window``)."""
GAUGES = (2.0, 2.5, 3.0, 3.5, 4.0)
"""Distances of the gauges from the paddle [depths d]."""


def wave_number(period: float, depth: float, g: float = G) -> float:
    """k [1/m] of the linear dispersion relation omega^2 = g k tanh(k d) (Newton, from the
    deep-water k = omega^2 / g; Dean & Dalrymple 1991, eq. 3.32)."""
    omega = 2.0 * math.pi / period
    k = max(omega * omega / g, omega / math.sqrt(g * depth))
    for _ in range(100):
        f = g * k * math.tanh(k * depth) - omega * omega
        df = g * math.tanh(k * depth) + g * k * depth / math.cosh(k * depth) ** 2
        step = f / df
        k -= step
        if abs(step) < 1e-14 * k:
            break
    return k


def piston_height_ratio(kd: float) -> float:
    """Biesel's H/S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd) of a piston wave maker."""
    return 2.0 * (math.cosh(2.0 * kd) - 1.0) / (math.sinh(2.0 * kd) + 2.0 * kd)


def group_speed(period: float, depth: float, g: float = G) -> float:
    """c_g = c/2 (1 + 2kd / sinh 2kd) [m/s], c = omega / k."""
    k = wave_number(period, depth, g)
    c = 2.0 * math.pi / period / k
    return 0.5 * c * (1.0 + 2.0 * k * depth / math.sinh(2.0 * k * depth))


def window(
    period: float, depth: float, gauge: float, length: float, waves: float | None = WAVES
) -> tuple:
    """(start, end) [s] of the measured window at a gauge ``gauge`` [m] from the paddle: from one
    period after the end of the ramp's wave front reaches it (t = ramp + x / c_g + T) for
    ``waves`` periods (None: as many as fit), ending at the latest one period before the wave
    reflected at the flume's end (x = ``length``) comes back ((2 length - x) / c_g)."""
    cg = group_speed(period, depth)
    start = RAMP_PERIODS * period + gauge / cg + period
    back = (2.0 * length - gauge) / cg - period
    return start, back if waves is None else min(start + waves * period, back)


def build(
    dx: float = 0.01,
    depth: float = 0.3,
    period: float = 0.95,
    stroke: float = 0.02,
    length: float = 8.4,
    end_time: float = 0.0,
) -> Scene:
    """The flume, the piston at x = 0 (its face; water for 0 <= x <= length) and the gauges
    ``GAUGES`` (2d to 4d from the paddle), named ``gauge_2.0d`` ... ``gauge_4.0d``.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10] that divides depth (0.3 m:
            0.015, 0.01, 0.0075 for d/dx = 20, 30, 40).
        depth [m]: still-water depth d. Allowed: > 0.
        period [s]: paddle period T. Allowed: > 0.
        stroke [m]: piston stroke S (x = S/2 sin(2 pi t / T), ramped over 2 T). Allowed: > 0.
        length [m]: water length in front of the paddle, to the end wall. Allowed: more than
            5 depths (the farthest gauge is at 4d).
        end_time [s]: simulated time (0: the end of the nearest gauge's measured window of
            ``WAVES`` periods). A longer run measures every gauge over more waves, up to one
            period before the end wall's reflection returns (``report``). Allowed: >= 0.
    """
    from warpsph.scene import require

    for name, value in (("depth", depth), ("period", period), ("stroke", stroke)):
        require(value > 0.0, name, value, "a number > 0")
    require(length > 5.0 * depth, "length", length, f"a number > 5 depth = {5 * depth:g} m")
    if end_time == 0.0:
        end_time = window(period, depth, GAUGES[0] * depth, length)[1] + 0.05 * period
    water = Fluid.water(sound_speed=10.0 * math.sqrt(G * depth), viscosity=0.0)
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=max(0.5, end_time / 20.0),
        probe_interval=period / 50.0,
    )
    layers = scene.wall_layers
    top = 1.6 * depth
    thickness = layers * dx
    behind = (layers + math.ceil(0.5 * stroke / dx) + 2) * dx  # room for the backward stroke
    scene.add_fluid(water, Box((0.0, 0.0), (length, depth)))
    scene.add_walls(Tank((-behind, 0.0), (length, top)))
    motion = Oscillate((0.5 * stroke, 0.0), 1.0 / period, ramp=RAMP_PERIODS * period)
    # the piston reaches down through the floor's layers (walls do not interact): no gap at
    # its lower corner for a fluid particle to be squeezed into between it and the floor
    floor = -layers * dx
    scene.add_wall(SolidBox((-thickness, floor), (0.0, top), hollow=False), "piston", motion)
    for distance in GAUGES:
        gauge = WaveGauge(f"gauge_{distance:.1f}d", (distance * depth,), bottom=0.0, top=top)
        scene.add_probe(gauge)
    return scene


STUDY = {
    "dx": (0.015, 0.01, 0.0075),
    "errors": ("wave_height_rel_error", "period_rel_error"),
}
"""Default ladder (d/dx = 20, 30, 40) and error metrics of ``warpsph study wave_maker_2d``."""

METRICS = {
    "wave_height_rel_error": Metric(
        "wave height, mean crest-to-trough of the 5 gauges (2d-4d)",
        "rel",
        "Biesel H = {height_theory:.4g} m (H/S = {height_ratio_theory:.4g}, kd = {kd:.3g});"
        " computed {height:.4g} m",
        0.05,
        "issue 18",
    ),
    "period_rel_error": Metric(
        "wave period, zero up-crossings, mean of the gauges",
        "rel",
        "paddle period {period_theory:.4g} s; computed {period:.4g} s",
        0.05,
        "issue 18",
    ),
    "first_harmonic_rel_error": Metric(
        "first-harmonic wave height, mean of the gauges",
        "rel",
        "Biesel (the linear part); computed {first_harmonic_height:.4g} m",
    ),
    "near_wave_height_rel_error": Metric(
        "wave height at the 2d gauge alone", "rel", "Biesel; computed {near_height:.4g} m"
    ),
    "height_decay_per_m": Metric("slope of ln H along the gauges", "1/m", "0 without damping"),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def zero_crossing_waves(t: np.ndarray, eta: np.ndarray) -> tuple:
    """(heights [m], periods [s]) of the waves between successive zero up-crossings of eta
    (crossing times interpolated linearly; height = max - min between them)."""
    up = np.flatnonzero((eta[:-1] < 0.0) & (eta[1:] >= 0.0))
    crossings = t[up] - eta[up] * (t[up + 1] - t[up]) / (eta[up + 1] - eta[up])
    heights, periods = [], []
    for a, b, ta, tb in zip(up[:-1], up[1:], crossings[:-1], crossings[1:]):
        heights.append(float(eta[a + 1 : b + 1].max() - eta[a + 1 : b + 1].min()))
        periods.append(float(tb - ta))
    return np.array(heights), np.array(periods)


def measure(t: np.ndarray, level: np.ndarray, span: tuple, period: float | None = None) -> dict:
    """Mean wave height and period of the gauge record ``level`` [m] in the window ``span``:
    elevation about the window's mean level, the waves between zero up-crossings; with
    ``period``, also the first-harmonic height 2 |a_1| (least squares of a mean and the first
    three harmonics of 1/period)."""
    inside = (t >= span[0]) & (t <= span[1]) & np.isfinite(level)
    t, level = t[inside], level[inside]
    empty = {"height": math.nan, "period": math.nan, "waves": 0, "first_harmonic": math.nan}
    if len(t) < 8:
        return empty
    eta = level - level.mean()
    heights, periods = zero_crossing_waves(t, eta)
    if len(heights) == 0:
        return empty
    out = {
        "height": float(heights.mean()),
        "period": float(periods.mean()),
        "waves": int(len(heights)),
        "mean_level": float(level.mean()),
        "first_harmonic": math.nan,
    }
    if period is not None:
        w = 2.0 * math.pi / period
        basis = [np.ones_like(t)]
        for n in (1, 2, 3):
            basis += [np.cos(n * w * t), np.sin(n * w * t)]
        c, *_ = np.linalg.lstsq(np.column_stack(basis), level, rcond=None)
        out["first_harmonic"] = 2.0 * float(math.hypot(c[1], c[2]))
    return out


def report(path, figures: bool = True) -> dict:
    """Wave height (mean crest-to-trough over the waves between zero up-crossings in each
    gauge's window, ``window``; the mean over the gauges) and period against Biesel's
    H = S (H/S)(kd) and the paddle's period; per gauge its height, period, waves and
    first-harmonic height; the slope of ln H along the gauges. ``figures``: also the 2d gauge's
    record over +-H/2."""
    from warpsph import RunFile

    run = RunFile(path)
    scene = run.scene
    depth = scene.fluids[0].shape.hi[1]
    length = scene.fluids[0].shape.hi[0]
    motion = scene.bodies[1].motion
    period = 1.0 / motion.frequency
    stroke = 2.0 * abs(motion.amplitude[0])
    k = wave_number(period, depth)
    ratio = piston_height_ratio(k * depth)
    theory = ratio * stroke
    out = {
        "kd": k * depth,
        "wavelength_theory": 2.0 * math.pi / k,
        "height_ratio_theory": ratio,
        "height_theory": theory,
        "period_theory": period,
        "stroke": stroke,
    }
    gauges = []
    # a run past the default end (the nearest gauge's WAVES periods) measures every gauge
    # over as many waves as it holds before the end wall's reflection returns
    nearest = min(probe.position[0] for probe in scene.probes)
    default_end = window(period, depth, nearest, length)[1] + 0.05 * period
    waves = None if scene.end_time > default_end + 1.0e-6 else WAVES
    for probe in scene.probes:
        series = run.series(probe.name, "probes")
        x = probe.position[0]
        span = window(period, depth, x, length, waves)
        span = (span[0], min(span[1], float(series.t.max())))
        found = measure(series.t, series["elevation"], span, period)
        gauges.append((probe.name, x, series, span, found))
    usable = [g for g in gauges if g[4]["waves"] > 0]
    out["gauge_x_m"] = [g[1] for g in usable]
    out["gauge_height_m"] = [g[4]["height"] for g in usable]
    out["gauge_period_s"] = [g[4]["period"] for g in usable]
    out["gauge_waves"] = [g[4]["waves"] for g in usable]
    out["gauge_first_harmonic_m"] = [g[4]["first_harmonic"] for g in usable]
    out["height"] = float(np.mean(out["gauge_height_m"])) if usable else math.nan
    out["period"] = float(np.mean(out["gauge_period_s"])) if usable else math.nan
    out["first_harmonic_height"] = (
        float(np.mean(out["gauge_first_harmonic_m"])) if usable else math.nan
    )
    out["near_height"] = gauges[0][4]["height"]
    out["wave_height_rel_error"] = out["height"] / theory - 1.0
    out["period_rel_error"] = out["period"] / period - 1.0
    out["first_harmonic_rel_error"] = out["first_harmonic_height"] / theory - 1.0
    out["near_wave_height_rel_error"] = out["near_height"] / theory - 1.0
    if len(usable) >= 2:
        slope = np.polyfit(out["gauge_x_m"], np.log(out["gauge_height_m"]), 1)[0]
        out["height_decay_per_m"] = float(slope)
    if figures:
        from pathlib import Path

        from warpsph.post import plot_lines

        path = Path(path)
        name, x, series, span, found = gauges[0]
        t, level = series.t, series["elevation"]
        mean = found.get("mean_level", depth)
        inside = t[(t >= span[0]) & (t <= span[1])]
        plot_lines(
            path.with_name(f"{path.stem}_gauge.png"),
            f"{name} at x = {x:.3g} m (window {span[0]:.2f}-{span[1]:.2f} s)",
            [
                ("warpsph", t, level - mean, "-"),
                ("Biesel +-H/2", inside, np.full(len(inside), 0.5 * theory), "--"),
                ("", inside, np.full(len(inside), -0.5 * theory), "--"),
            ],
            "t [s]",
            "elevation [m]",
        )
    return out


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "wave_maker_2d", *__import__("sys").argv[1:]]))
