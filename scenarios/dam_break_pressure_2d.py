"""Dam-break impact pressure on the downstream wall (Lobovsky et al. 2014, H = 0.3 m, 2D).

Lobovsky, Botia-Vera, Castellana, Mas-Soler & Souto-Iglesias 2014, "Experimental investigation
of dynamic pressure loads during dam break", J. Fluids Struct. 48:407-434 (H = 300 mm case,
~100 repetitions; data in ``dam_break_pressure_lobovsky2014/``). A closed 2D tank 1.61 m long
and 0.6 m high (the lid is a wall: the run-up jet cannot leave the tank); a water column 0.6 m
long and H = 0.3 m high against the upstream wall, at rest with its hydrostatic density and
released at t = 0 (no gate). Four sensors on the downstream wall's face at z = 3, 15, 30 and
80 mm; each is sampled twice: a ``WallPressureProbe`` on the face (the wall particles' Adami
pressure: what the structure feels) and a fluid ``PressureProbe`` half a dx inside the fluid
from the face (where the first fluid row sits at rest). The face is where the tank's inside ends
on the lattice, floor(1.61 / dx) dx (1.60 m at dx = 0.02 m, 1.61 m at dx = 0.01 and 0.005 m).
Compared in T = t sqrt(g/H) and P = p / (rho0 g H): onset, first peak, mean over
3.5 <= T <= 5.5, the secondary peak near T ~ 6 and the noise (see ``report``).
"""

import math

import numpy as np

from warpsph import Box, Fluid, PressureProbe, Scene, Tank, WallPressureProbe
from warpsph.metrics import Metric

H = 0.3  # water column height [m]
COLUMN_LENGTH = 0.6  # [m]
TANK_LENGTH = 1.61  # [m]
TANK_HEIGHT = 0.6  # [m]
SENSORS = (0.003, 0.015, 0.030, 0.080)  # sensors 1-4: height on the downstream wall [m]
KINDS = ("wall", "fluid")  # the two probes of each sensor
G = 9.81
DATA = "dam_break_pressure_lobovsky2014"

ONSET_P = 0.1
"""Onset: the first crossing of P = 0.1 (linear between samples; a dry probe reads 0)."""
SMOOTHING = 0.010
"""Width [s] of the centred moving average (10 ms: 0.057 in T) of the smoothed peaks and noise."""
PEAK_WINDOW = (2.0, 3.5)  # T: the first peak (sensor 2)
MEAN_WINDOW = (3.5, 5.5)  # T: the mean
SECONDARY_WINDOW = (5.5, 7.0)  # T: the secondary peak (the plunging jet's return)
NOISE_WINDOW = (2.0, 7.0)  # T: RMS of raw minus smoothed


def build(
    dx: float = H / 30,
    end_time: float = 7.0 / math.sqrt(G / H),
    q1: float = 0.05,
    q2: float = 0.0,
    sound_speed_factor: float = 20.0,
    probe_interval: float = 5.0e-4,
) -> Scene:
    """The tank, the column against its upstream wall, and the four sensors (two probes each).

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; H/15 to H/60 (0.02 to 0.005).
        end_time [s]: simulated time (default T = t sqrt(g/H) = 7: t = 1.224 s). Allowed: > 0 (the
            data cover T <= 7).
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
        sound_speed_factor: k of c0 = k sqrt(g H) (20: c0 = 34.3 m/s, ten times the Ritter
            front speed 2 sqrt(g H)). Allowed: > 0.
        probe_interval [s]: time between probe samples (0.5 ms resolves the impact's rise of a
            few ms). Allowed: > 0.
    """
    from warpsph.errors import require
    from warpsph.options import finite

    require(
        finite(sound_speed_factor) and sound_speed_factor > 0,
        "sound_speed_factor",
        sound_speed_factor,
        "a number > 0 (c0 = k sqrt(g H))",
    )
    water = Fluid.water(sound_speed=sound_speed_factor * math.sqrt(G * H), q1=q1, q2=q2)
    scene = Scene(dim=2, dx=dx, end_time=end_time, output_interval=end_time / 50, gravity=(0, -G))
    scene.probe_interval = probe_interval
    scene.add_fluid(water, Box((0.0, 0.0), (COLUMN_LENGTH, H)))
    scene.add_walls(Tank((0.0, 0.0), (TANK_LENGTH, TANK_HEIGHT), open_top=False), name="tank")
    face = wall_face(dx)
    for n, z in enumerate(SENSORS, start=1):
        scene.add_probe(WallPressureProbe(f"sensor{n}_wall", (face, z)))
        scene.add_probe(PressureProbe(f"sensor{n}_fluid", (face - 0.5 * dx, z)))
    return scene


def wall_face(dx: float) -> float:
    """x [m] of the downstream wall's face: the tank's inside as the lattice sees it."""
    return math.floor(TANK_LENGTH / dx + 1e-6) * dx


REPORTS_STOPPED_RUNS = True
"""The report measures a run the health monitor stopped, up to its last sample (each window cut
there, or dropped when less than half is left): ``warpsph run`` prints it after a failure and
``warpsph study`` keeps its metrics (marked unstable; orders are fitted to finished runs)."""

STUDY = {
    "dx": (H / 15, H / 30, H / 45),
    "errors": (
        "sensor2_mean_rel_error",
        "sensor2_peak_rel_error",
        "sensor2_smoothed_peak_rel_error",
        "onset_error",
    ),
}
"""Default ladder (H/15 .. H/45) and error metrics of ``warpsph study dam_break_pressure_2d``:
magnitudes for the wall probe (|sim / exp - 1| of sensor 2's mean and first peak, raw and
smoothed; the largest |onset error| in T over the four sensors)."""


# -- the experiment ---------------------------------------------------------------------------
def read_data(name):
    from warpsph.analysis import read_reference, reference_file

    return read_reference(reference_file(DATA, name))


def experiment() -> dict:
    """{sensor: (T, P)} of the experiment: sensor 2's median curve, the single digitised curves
    of sensors 1, 3 and 4 (sorted by T, stable: the digitisation's vertical runs kept in order);
    and "band": (T, P 2.5 %, P 97.5 %) of sensor 2."""
    percentiles = read_data("lobovsky2014_H300_sensor2_percentiles.csv")
    out = {2: (percentiles["T"], percentiles["P_median"])}
    out["band"] = (percentiles["T"], percentiles["P_p2.5"], percentiles["P_p97.5"])
    digitised = read_data("lobovsky2014_H300_sensors_1_3_4_digitised.csv")
    for n in (1, 3, 4):
        rows = digitised["sensor"] == n
        order = np.argsort(digitised["T"][rows], kind="stable")
        out[n] = (digitised["T"][rows][order], digitised["P"][rows][order])
    return out


# -- signal measures --------------------------------------------------------------------------
def onset(T, P, threshold: float = ONSET_P):
    """First T where P reaches ``threshold`` (linear between the samples around it; NaN read
    as 0); None if it never does."""
    P = np.nan_to_num(P, nan=0.0)
    above = np.flatnonzero(P >= threshold)
    if not len(above):
        return None
    k = above[0]
    if k == 0 or P[k] == P[k - 1]:
        return float(T[k])
    return float(T[k - 1] + (threshold - P[k - 1]) / (P[k] - P[k - 1]) * (T[k] - T[k - 1]))


def moving_average(T, P, width: float):
    """Centred moving average of P over |T' - T| <= width / 2 (NaN read as 0)."""
    P = np.nan_to_num(P, nan=0.0)
    total = np.concatenate([[0.0], np.cumsum(P)])
    lo = np.searchsorted(T, T - 0.5 * width, side="left")
    hi = np.searchsorted(T, T + 0.5 * width, side="right")
    return (total[hi] - total[lo]) / (hi - lo)


def clipped(window, end_T: float):
    """``window`` (T) cut at the run's last sample ``end_T`` (a run the health monitor
    stopped); None if less than half of it is left."""
    lo, hi = window
    hi = min(hi, end_T)
    return (lo, hi) if hi - lo >= 0.5 * (window[1] - window[0]) else None


def _inside(T, window):
    return (T >= window[0]) & (T <= window[1])


def peak(T, P, window):
    """(max P, its T) over ``window`` (T), or (None, None) without a window."""
    if window is None:
        return None, None
    inside = _inside(T, window)
    k = np.flatnonzero(inside)[np.argmax(np.nan_to_num(P[inside], nan=-np.inf))]
    return float(P[k]), float(T[k])


def mean(T, P, window):
    """Time mean of P over ``window`` (T; NaN read as 0): the integral over the window's
    length (linear between samples), or None without a window."""
    if window is None:
        return None
    grid = np.linspace(window[0], window[1], 4001)
    return float(np.mean(np.interp(grid, T, np.nan_to_num(P, nan=0.0))))


def noise(T, P, smooth, window):
    """RMS of raw minus smoothed P over ``window`` (T; NaN read as 0), or None."""
    if window is None:
        return None
    inside = _inside(T, window)
    return float(np.sqrt(np.mean((np.nan_to_num(P[inside], nan=0.0) - smooth[inside]) ** 2)))


def _error(value, reference, relative: bool):
    if value is None or reference is None:
        return None
    return value / reference - 1.0 if relative else value - reference


def measures(T, P, width_T: float, windows: dict) -> dict:
    """The compared quantities of one curve (T, P): onset, first peak raw and smoothed,
    mean, smoothed secondary peak, noise, over ``windows`` ({"peak", "mean", "secondary",
    "noise"}: (lo, hi) in T, or None: the quantity is None)."""
    smooth = moving_average(T, P, width_T)
    peak_P, peak_T = peak(T, P, windows["peak"])
    smoothed_P, smoothed_T = peak(T, smooth, windows["peak"])
    secondary_P, secondary_T = peak(T, smooth, windows["secondary"])
    return {
        "onset_T": onset(T, P),
        "peak_P": peak_P,
        "peak_T": peak_T,
        "smoothed_peak_P": smoothed_P,
        "smoothed_peak_T": smoothed_T,
        "mean_P": mean(T, P, windows["mean"]),
        "secondary_peak_P": secondary_P,
        "secondary_peak_T": secondary_T,
        "noise_P": noise(T, P, smooth, windows["noise"]),
    }


def sensor_series(path) -> dict:
    """{(kind, sensor): (T, P)} of the run (kind "wall" or "fluid", sensor 1-4), NaN where dry."""
    from warpsph import RunFile

    run = RunFile(path)
    scene = run.scene
    g = float(np.linalg.norm(scene.gravity))
    scale = scene.fluid.rest_density * g * H
    out = {}
    for kind in KINDS:
        for n in range(1, len(SENSORS) + 1):
            series = run.series(f"sensor{n}_{kind}", group="probes")
            out[kind, n] = (series.t * math.sqrt(g / H), series["p"] / scale)
    return out


METRICS = {
    "wall_sensor2_mean_P": Metric(
        "sensor 2 mean P, 3.5 <= T <= 5.5 (wall probe)",
        "",
        "experiment median {exp_sensor2_mean_P:.3g}",
        (0.47, 0.70),
        "validation README (the percentile band)",
    ),
    "wall_sensor2_peak_rel_error": Metric(
        "sensor 2 first peak, raw, 2 <= T <= 3.5",
        "rel",
        "median {exp_sensor2_peak_P:.3g}; computed {wall_sensor2_peak_P:.3g}",
        0.20,
        "validation README",
    ),
    "wall_sensor2_smoothed_peak_P": Metric(
        "sensor 2 first peak, 10 ms mean",
        "",
        "median, same filter {exp_sensor2_smoothed_peak_P:.3g}",
    ),
    "onset_error": Metric(
        "onset T, worst of sensors 1-4 (wall probe)",
        "",
        "the experiment's onsets",
        0.05,
        "validation README",
    ),
    "wall_sensor1_mean_rel_error": Metric("sensor 1 mean P", "rel", "the digitised curve"),
    "wall_sensor3_mean_rel_error": Metric("sensor 3 mean P", "rel", "the digitised curve"),
    "wall_sensor4_mean_rel_error": Metric("sensor 4 mean P", "rel", "the digitised curve"),
}
"""What the report's figures are judged against (``warpsph.metrics``); P = p / (rho0 g H),
T = t sqrt(g / H)."""


def report(path, figures: bool = True) -> dict:
    """Per sensor and probe kind (wall, fluid), in T = t sqrt(g/H) and P = p / (rho0 g H):
    the onset T (first crossing of P = 0.1), the mean over 3.5 <= T <= 5.5, the secondary peak
    over 5.5 <= T <= 7 (of the 10 ms moving average), the noise (RMS of raw minus the 10 ms
    moving average over 2 <= T <= 7); for sensor 2 also the first peak over 2 <= T <= 3.5, raw
    and of the moving average. Each with the experiment's value (``exp_...``: sensor 2's median
    curve, the digitised single curves of sensors 1, 3, 4; the same measures of these curves,
    the smoothed ones with the same filter) and the error (T: sim - exp; P: sim / exp - 1).
    A dry probe reads P = 0 in every measure. A run stopped early (the health monitor) is
    measured up to its last sample: each window is cut there (``*_window_T`` says which was
    used; the experiment is measured over the same) and is None where less than half of it is
    left. ``figures``: also ``RUN_pressure.png``, P(T) of every sensor against the
    experiment, beside the run file."""
    series = sensor_series(path)
    width_T = SMOOTHING * math.sqrt(G / H)
    reference = experiment()
    end_T = min(float(T[-1]) for T, _ in series.values())
    windows = {
        "peak": clipped(PEAK_WINDOW, end_T),
        "mean": clipped(MEAN_WINDOW, end_T),
        "secondary": clipped(SECONDARY_WINDOW, end_T),
        "noise": clipped(NOISE_WINDOW, end_T),
    }
    exp = {n: measures(*reference[n], width_T, windows) for n in range(1, len(SENSORS) + 1)}
    band_T, low, high = reference["band"]
    out = {"end_T": end_T, "onset_threshold_P": ONSET_P, "smoothing_ms": SMOOTHING * 1e3}
    for name, window in windows.items():
        out[f"{name}_window_T"] = None if window is None else list(window)
    out["exp_sensor2_peak_band"] = [peak(band_T, c, windows["peak"])[0] for c in (low, high)]
    out["exp_sensor2_mean_band"] = [mean(band_T, c, windows["mean"]) for c in (low, high)]
    compared = {
        "onset_T": ("onset_error", False),
        "mean_P": ("mean_rel_error", True),
        "secondary_peak_P": ("secondary_peak_rel_error", True),
        "secondary_peak_T": ("secondary_peak_T_error", False),
    }
    first_peak = {
        "peak_P": ("peak_rel_error", True),
        "peak_T": ("peak_T_error", False),
        "smoothed_peak_P": ("smoothed_peak_rel_error", True),
        "smoothed_peak_T": ("smoothed_peak_T_error", False),
    }
    for n in range(1, len(SENSORS) + 1):
        keys = dict(compared, **(first_peak if n == 2 else {}))
        for key in keys:
            out[f"exp_sensor{n}_{key}"] = exp[n][key]
        if n == 2:
            out["exp_sensor2_noise_P"] = exp[2]["noise_P"]  # (of the median of ~100 curves)
    for kind in KINDS:
        for n in range(1, len(SENSORS) + 1):
            sim = measures(*series[kind, n], width_T, windows)
            keys = dict(compared, **(first_peak if n == 2 else {}))
            for key, (error, relative) in keys.items():
                out[f"{kind}_sensor{n}_{key}"] = sim[key]
                out[f"{kind}_sensor{n}_{error}"] = _error(sim[key], exp[n][key], relative)
            out[f"{kind}_sensor{n}_noise_P"] = sim["noise_P"]
    onsets = [out[f"wall_sensor{n}_onset_error"] for n in range(1, len(SENSORS) + 1)]
    for key in ("mean_rel_error", "peak_rel_error", "smoothed_peak_rel_error"):
        value = out[f"wall_sensor2_{key}"]
        out[f"sensor2_{key}"] = None if value is None else abs(value)
    out["onset_error"] = None if None in onsets else max(abs(e) for e in onsets)
    if figures:
        _figure(path, series, reference, width_T)
    return out


def _figure(path, series, reference, width_T):
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), dpi=120, sharex=True)
    top = 3.0
    for n, ax in enumerate(axes.ravel(), start=1):
        if n == 2:
            T, low, high = reference["band"]
            ax.fill_between(T, low, high, color="0.75", label="experiment, 2.5-97.5 %")
            ax.plot(*reference[2], "k-", linewidth=1.0, label="experiment, median")
        else:
            ax.plot(*reference[n], "k.-", linewidth=0.8, markersize=3, label="experiment")
        T, P = series["wall", n]
        ax.plot(T, P, "-", color="tab:blue", alpha=0.3, linewidth=0.5, label="wall probe, raw")
        ax.plot(T, moving_average(T, P, width_T), "-", color="tab:blue", label="wall, 10 ms mean")
        T, P = series["fluid", n]
        smooth = moving_average(T, P, width_T)
        ax.plot(T, smooth, "--", color="tab:orange", label="fluid probe, 10 ms mean")
        raw_max = float(np.nanmax(np.concatenate([series[k, n][1] for k in KINDS])))
        ax.set_ylim(-0.3, top)
        ax.set_xlim(1.5, 7.0)
        clipped = f" (raw max {raw_max:.3g}, clipped)" if raw_max > top else ""
        ax.set_title(f"sensor {n}, z = {SENSORS[n - 1] * 1e3:g} mm{clipped}", fontsize=10)
        ax.grid(alpha=0.3)
        if n > 2:
            ax.set_xlabel("T = t √(g/H)")
        if n % 2 == 1:
            ax.set_ylabel("P = p / (ρ g H)")
        if n == 2:
            ax.legend(fontsize=8, loc="upper right")
    fig.suptitle(
        f"{path.stem}: wall pressure vs Lobovsky et al. 2014 (H = 0.3 m); "
        "wall probe on the face, fluid probe dx/2 inside",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path.with_name(f"{path.stem}_pressure.png"))
    plt.close(fig)


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "dam_break_pressure_2d", *__import__("sys").argv[1:]]))
