"""Seed case A: 2D dam break over a wet bottom (Janosi et al. 2004, SPHERIC test 5).

Reservoir 0.38 m long, h0 = 0.15 m deep, behind a thin gate at x = 0.38 m that is pulled up at
1.5 m/s (SPHysics test 2, Crespo et al. 2008), or removed at t = 0 (``gate="removed"``);
downstream a wet bed of depth ``bed_depth`` (0.018 m, or 0.038 m for the digitised outlines).
The flume is cut at 2 m, far enough that the bore does not reach the end before 1.2 s. The gate
plate is ceil(2h/dx) particles thick and starts at x = 0.38 m; the bed starts behind it. Frames
fall on the experiment's snapshot times as well as every 0.01 s.
"""

import math
from pathlib import Path

import numpy as np

from warpsph import Box, Fluid, Plate, Scene, Tank, Translate
from warpsph.metrics import Metric

RESERVOIR_LENGTH = 0.38
RESERVOIR_DEPTH = 0.15
FLUME_LENGTH = 2.0
TANK_HEIGHT = 0.3
SNAPSHOTS = (0.156, 0.219, 0.281, 0.343, 0.406, 0.468, 0.531, 0.593)
DATA = "wet_bed_dam_break_janosi2004"
G = 9.81


def build(
    dx: float = 0.005,
    bed_depth: float = 0.018,
    gate_speed: float = 1.5,
    gate: str = "lifted",
    end_time: float = 1.0,
    q1: float = 0.05,
    q2: float = 0.0,
) -> Scene:
    """The reservoir behind the gate (lifted at ``gate_speed`` or removed) and the wet bed
    downstream.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10].
        bed_depth [m]: depth of the still water downstream of the gate. Allowed: > 0, >= dx to hold
            a layer (0.018 or 0.038 m for the data).
        gate_speed [m/s]: speed at which the gate is pulled up. Allowed: a finite number (lifted
            gate).
        gate: how the gate opens. Allowed: lifted or removed.
        end_time [s]: simulated time. Allowed: > 0 (the photographs cover 0.156 to 0.593 s; the
            bore speed against Stoker is fitted over 0.4 to 1.0 s, ``BORE_WINDOW``).
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
    """
    from warpsph.scene import require

    require(gate in ("lifted", "removed"), "gate", gate, "lifted or removed")
    water = Fluid.water(max_speed=2.5 * (G * RESERVOIR_DEPTH) ** 0.5, q1=q1, q2=q2)
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=0.01,
        gravity=(0.0, -G),
        snapshot_times=tuple(t for t in SNAPSHOTS if t <= end_time),
    )
    layers = scene.wall_layers
    gate_end = RESERVOIR_LENGTH + layers * dx
    scene.add_fluid(water, Box((0.0, 0.0), (RESERVOIR_LENGTH, RESERVOIR_DEPTH)))
    flume_end = math.floor(FLUME_LENGTH / dx + 1e-6) * dx  # the tank's inside on its lattice
    scene.add_fluid(water, Box((gate_end, 0.0), (flume_end, bed_depth)))
    scene.add_walls(Tank((0.0, 0.0), (FLUME_LENGTH, TANK_HEIGHT)), name="flume")
    rise = 0.0
    if gate == "lifted":
        scene.add_wall(
            Plate(x=RESERVOIR_LENGTH, bottom=0.0, top=RESERVOIR_DEPTH + 0.01),
            name="gate",
            motion=Translate((0.0, gate_speed)),
        )
        rise = gate_speed * end_time
    margin = 2 * layers * dx
    top = max(TANK_HEIGHT, RESERVOIR_DEPTH + 0.01 + rise) + margin
    scene.domain = ((-margin, -margin), (FLUME_LENGTH + margin, top))
    return scene


def stoker(bed_depth: float) -> dict:
    """Stoker's bore for this bed depth: speed S [m/s] and position from the gate per time."""
    from warpsph.analysis import read_reference, reference_file

    table = read_reference(reference_file(DATA, "stoker_wetbed_analytic_h0_0.15.csv"))
    rows = np.isclose(table["d_m"], bed_depth)
    if not rows.any():
        return {}
    return {
        "speed": float(table["S_m_per_s"][rows][0]),
        "h_m": float(table["h_m_m"][rows][0]),  # depth behind the bore [m]
        "t": table["t_s"][rows],
        "x": table["x_bore_from_gate_m"][rows],
    }


def lattice_bed_depth(scene) -> float:
    """The bed depth [m] the lattice holds: its top row + dx/2 (whole rows only: 0.015 m of a
    nominal 0.018 m at dx = 5 mm, 0.035 of 0.038)."""
    block = scene.fluids[1].shape
    return float(block.points(scene.dx, scene.wall_layers)[:, 1].max() + 0.5 * scene.dx)


def fronts(path, level=None):
    """(scene, times [s], front position from the gate [m]) of every frame: the largest x whose
    connected water column (``analysis.connected_surface_profile``: spray and a tongue above an
    air gap left out) exceeds ``level`` [m] (None: the bed depth + 1 cm, the definition of the
    derived data), the bed depth as the lattice holds it (``lattice_bed_depth``), not the
    nominal one."""
    from warpsph import RunFile
    from warpsph.analysis import connected_surface_profile, front_position

    run = RunFile(path)
    scene = run.scene
    if level is None:
        level = lattice_bed_depth(scene) + 0.01
    times, positions = [], []
    for frame in run.frames():
        data = frame.fields("x", "body")
        centres, height = connected_surface_profile(
            data["x"], data["body"], scene.dx, 0.0, FLUME_LENGTH
        )
        times.append(frame.time)
        positions.append(front_position(centres, height, level) - RESERVOIR_LENGTH)
    return scene, np.array(times), np.array(positions)


STUDY = {
    "dx": (0.01, 0.0075, 0.005, 0.0035, 0.0025),
    "errors": ("front_max_abs_error_m", "surface_rms_max_m", "bore_speed_abs_rel_error"),
}
"""Default ladder and error metrics of ``warpsph study dam_break_wet_2d`` (front and surface
errors exist for bed_depth=0.038, the case with digitised outlines)."""

MAX_LAG = 0.1
"""Largest clock delay [s] of the experiment tried when aligning the fronts (see report)."""

BORE_WINDOW = (0.4, 1.0)
"""Times [s] over which the bore speed is fitted against Stoker's. Stoker's bore is the
self-similar solution of an instantaneous removal; the computed bore forms behind it (6-7 cm
behind at 0.2-0.3 s, with a lifted gate and with a removed one alike, in both presets) and runs
on its line from about 0.4 s, so a fit that starts earlier measures the catch-up of the forming
bore, not its speed (docs/accuracy.md). The wave reflected from the reservoir's end wall (head at
u_m + sqrt(g h_m) ~ 1.5 m/s from t ~ 0.31 s) reaches the bore only after ~5 s; the 2 m flume
holds the bore to ~1.3 s."""

EARLY_WINDOW = (0.2, 0.55)
"""Times [s] of the photographs' span over which the front speed is compared with the
experiment's (the same definition, bed + 1 cm, over the same photographs), and the window of the
earlier bore-speed fit (kept as ``bore_speed_early``)."""


def fitted_speed(times, positions, window) -> tuple[float, float, int]:
    """Least-squares slope [m/s] of position against time inside ``window`` (finite points),
    its standard error [m/s] and the number of points; NaN where fewer than three points."""
    inside = (times >= window[0] - 1e-9) & (times <= window[1] + 1e-9) & np.isfinite(positions)
    n = int(inside.sum())
    if n < 3:
        return float("nan"), float("nan"), n
    t, x = times[inside], positions[inside]
    slope, intercept = np.polyfit(t, x, 1)
    residual = x - (slope * t + intercept)
    error = np.sqrt(residual @ residual / (n - 2) / np.sum((t - t.mean()) ** 2))
    return float(slope), float(error), n


METRICS = {
    "bore_speed_rel_error": Metric(
        "bore speed, fitted over 0.4-1.0 s",
        "rel",
        "Stoker {bore_speed_stoker:.4g} m/s at the lattice depths; computed {bore_speed:.4g}"
        " ± {bore_speed_stderr:.2g} m/s",
        0.10,
        "docs/accuracy.md",
    ),
    "front_speed_rel_error": Metric(
        "front speed over the photographs",
        "rel",
        "experiment {front_speed_experiment:.4g} m/s; computed {front_speed:.4g} m/s",
        0.10,
        "docs/accuracy.md",
    ),
    "surface_rms_max_m": Metric(
        "surface RMS, 0.38 <= x <= 1.04 m, worst snapshot",
        "m",
        "the photographs' outlines",
        0.015,
        "docs/accuracy.md",
    ),
    "front_max_abs_error_m": Metric("front position, worst snapshot", "m", "the photographs"),
    "front_aligned_max_abs_error_m": Metric(
        "front position after the clock delay, worst snapshot",
        "m",
        "the photographs, delayed {front_lag_s:.3g} s",
    ),
}
"""What the report's figures are judged against (``warpsph.metrics``); the front and surface
figures exist for bed_depth = 0.038 m, the case with digitised outlines."""


def report(path, figures: bool = True) -> dict:
    """Front per snapshot (vs the derived d = 38 mm data and vs Stoker), bore speed vs Stoker
    (``analysis.stoker_bore`` for the reservoir and bed depths the lattice holds; the bore
    where the connected water column crosses halfway from the bed to Stoker's h_m, fitted over
    ``BORE_WINDOW`` once the bore has formed, with the slope's standard error; a run that ends
    before 0.7 s is fitted over ``EARLY_WINDOW`` and says so in ``bore_speed_window_s``; the
    early fit and the nominal-depth Stoker speed beside it), the d = 38 mm front speed (bed
    + 1 cm) against the photographs' over the same window,
    RMS surface-height error over 0.38 <= x <= 1.04 m against the d = 38 mm outlines. Also the
    experiment's clock delay that best aligns the fronts (0 <= lag <= 0.1 s) and the errors
    after that shift, reported apart from the raw errors. ``figures``: also write the snapshot
    PNGs (outlines drawn over them) and the front-position plot beside the run file."""
    from warpsph import RunFile
    from warpsph.analysis import (
        fit_time_lag,
        read_reference,
        reference_file,
        surface_profile,
        upper_envelope,
    )
    from warpsph.post import plot_lines, render

    scene, times, positions = fronts(path)
    bed = scene.fluids[1].shape.hi[1]
    snapshots = [t for t in SNAPSHOTS if t <= times.max() + 1e-9]
    at = np.interp(snapshots, times, positions)
    out = {"snapshot_t": snapshots, "front_from_gate_m": at.tolist()}
    bore = stoker(round(bed, 3))
    if bore:  # Stoker for the depths the lattice holds; the bore halfway up to its h_m
        from warpsph.analysis import stoker_bore

        d = lattice_bed_depth(scene)
        h0 = float(scene.fluids[0].shape.points(scene.dx, 0)[:, 1].max() + 0.5 * scene.dx)
        lattice = stoker_bore(h0, d)
        out["bed_depth_lattice_m"] = d
        out["bore_speed_stoker_nominal"] = bore["speed"]
        bore = {
            **bore,
            "speed": lattice["speed"],
            "t": bore["t"],
            "x": lattice["speed"] * bore["t"],
        }
        out["bore_level_m"] = 0.5 * (d + lattice["h_m"])
        _, times_bore, positions_bore = fronts(path, out["bore_level_m"])
    else:
        times_bore, positions_bore = times, positions
    end = float(times_bore.max())
    window = (BORE_WINDOW[0], min(BORE_WINDOW[1], end))
    speed, error, _ = fitted_speed(times_bore, positions_bore, window)
    early, early_error, _ = fitted_speed(times_bore, positions_bore, EARLY_WINDOW)
    if window[1] - window[0] < 0.3 or not np.isfinite(speed):  # too short a run: the early fit
        window, speed, error = EARLY_WINDOW, early, early_error
    if np.isfinite(speed):
        out["bore_speed"] = speed
        out["bore_speed_stderr"] = error
        out["bore_speed_window_s"] = list(window)
        out["bore_speed_early"] = early
        if bore:
            out["bore_speed_stoker"] = bore["speed"]
            out["bore_speed_rel_error"] = speed / bore["speed"] - 1.0
            out["bore_speed_abs_rel_error"] = abs(out["bore_speed_rel_error"])
            out["bore_speed_early_rel_error"] = early / bore["speed"] - 1.0
            ideal = np.interp(snapshots, bore["t"], bore["x"])
            out["front_minus_stoker_m"] = (at - ideal).tolist()
            formed = (times_bore >= BORE_WINDOW[0]) & np.isfinite(positions_bore)
            if formed.any():  # the bore's lead over Stoker's line after it has formed [m]
                lead = positions_bore[formed] - bore["speed"] * times_bore[formed]
                out["bore_minus_stoker_late_m"] = float(np.mean(lead))
    overlays = {}
    reference = []
    if np.isclose(bed, 0.038):
        derived = read_reference(
            reference_file(DATA, "spheric_test5_janosi2004_d38mm_front_derived.csv")
        )
        measured = np.interp(snapshots, derived["t_s"], derived["front_from_gate_m"])
        out["front_error_m"] = (at - measured).tolist()
        out["front_max_abs_error_m"] = float(np.abs(at - measured).max())
        out["front_mean_abs_error_m"] = float(np.abs(at - measured).mean())
        photographs = np.asarray(snapshots)
        data_speed, _, _ = fitted_speed(photographs, measured, EARLY_WINDOW)
        run_speed, _, _ = fitted_speed(times, positions, EARLY_WINDOW)
        if np.isfinite(data_speed) and np.isfinite(run_speed):  # same definition and window
            out["front_speed_experiment"] = data_speed
            out["front_speed"] = run_speed
            out["front_speed_rel_error"] = run_speed / data_speed - 1.0
        out["front_max_rel_error"] = float(np.abs(at / measured - 1.0).max())
        ok = np.isfinite(positions)
        lag, aligned = fit_time_lag(times[ok], positions[ok], snapshots, measured, MAX_LAG)
        out["front_lag_s"] = lag
        out["front_aligned_max_abs_error_m"] = float(np.abs(aligned * measured).max())
        out["front_aligned_max_rel_error"] = float(np.abs(aligned).max())
        outline = read_reference(
            reference_file(DATA, "spheric_test5_janosi2004_d38mm_surface_profiles.csv")
        )
        rms = []
        run = RunFile(path)
        for t in snapshots:
            data = run.frame_at(t).fields("x", "body")
            centres, height = surface_profile(data["x"], data["body"], scene.dx, 0.38, 1.04)
            rows = np.isclose(outline["t_s"], t)
            ox, oy = outline["x_cm"][rows] / 100, outline["y_cm"][rows] / 100
            overlays[t] = (ox, oy)
            envelope = upper_envelope(ox, oy, centres, scene.dx)
            ok = np.isfinite(envelope) & np.isfinite(height)
            rms.append(float(np.sqrt(np.mean((height[ok] - envelope[ok]) ** 2))))
        out["surface_rms_m"] = rms
        out["surface_rms_max_m"] = max(rms)
        reference.append(
            ("Jánosi 2004 (derived front)", derived["t_s"], derived["front_from_gate_m"], "o")
        )
    if bore:
        reference.append(("Stoker bore", bore["t"], bore["x"], "--"))
    if figures:
        render(
            path,
            "pressure",
            snapshots,
            Path(path).parent,
            window=(-0.03, 1.6, -0.03, 0.2),
            overlays=overlays,
        )
        plot_lines(
            Path(path).with_name(f"{Path(path).stem}_front.png"),
            "front position",
            [("warpsph", times, positions, "-"), *reference],
            "t [s]",
            "front from the gate [m]",
        )
    return out


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "dam_break_wet_2d", *__import__("sys").argv[1:]]))
