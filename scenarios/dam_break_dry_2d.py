"""Classic dry dam break: a water column a wide and 2a high collapses onto a dry bed (2D).

Martin & Moyce 1952 (a = 2.25 in = 0.05715 m, Table 2 front, Table 6 residual column height,
Fig. 3 digitisations), Koshizuka & Oka 1996 (experiment), Ritter 1892 (upper bound of the front).
Front Z = x_front / a against T = t sqrt(2 g / a); column height H = eta / (2a) at the back wall
against tau = t sqrt(g / a). The tank is 6a long, so the front meets the far wall only at
T ~ 4.3, after the end time (t = 0.22 s: T = 4.1, tau = 2.9).
"""

import math

import numpy as np

from warpsph import Box, Fluid, Scene, Tank
from warpsph.metrics import Metric

COLUMN_WIDTH = 0.05715  # a [m]
G = 9.81
DATA = "dry_dam_break"


def build(
    dx: float = COLUMN_WIDTH / 40,
    width: float = COLUMN_WIDTH,
    end_time: float = 0.22,
    q1: float = 0.05,
    q2: float = 0.0,
    tank_length: float = 6.0,
) -> Scene:
    """``tank_length`` in units of a (6: the front meets the far wall after the end time; the
    benchmark and the stability suite use 4, so that it hits the wall).

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; a/20 to a/60 in the study ladder.
        width [m]: width a of the water column (its height is 2a). Allowed: > 0.
        end_time [s]: simulated time. Allowed: > 0 (the data cover T = t sqrt(2g/a) <= 4).
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
        tank_length: tank length in units of a. Allowed: > 1 (6: the front hits no wall by 0.22 s).
    """
    a = width
    water = Fluid.water(max_speed=2.0 * (2.0 * G * a) ** 0.5, q1=q1, q2=q2)
    snapshots = tuple(T / np.sqrt(2 * G / a) for T in (1.0, 2.0, 3.0, 4.0))
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=end_time / 50,
        gravity=(0.0, -G),
        snapshot_times=tuple(float(t) for t in snapshots if t <= end_time),
    )
    scene.add_fluid(water, Box((0.0, 0.0), (a, 2.0 * a)))
    scene.add_walls(Tank((0.0, 0.0), (tank_length * a, 3.0 * a)), name="tank")
    return scene


def front_and_height(path):
    """(t [s], x_front [m], eta [m]) per frame: the largest x of a fluid particle + dx/2, and the
    highest fluid particle within 2 dx of the back wall + dx/2 (the residual column)."""
    from warpsph import FLUID, RunFile

    run = RunFile(path)
    scene = run.scene
    dx = scene.dx
    rows = []
    for frame in run.frames():
        data = frame.fields("x", "body")
        fluid = data["x"][data["body"] == FLUID]
        back = fluid[fluid[:, 0] < 2.0 * dx]
        eta = back[:, 1].max() + 0.5 * dx if len(back) else 0.0
        rows.append((frame.time, fluid[:, 0].max() + 0.5 * dx, eta))
    return np.array(rows), scene


def read_data(name):
    from warpsph.analysis import read_reference, reference_file

    return read_reference(reference_file(DATA, name))


STUDY = {
    "dx": (COLUMN_WIDTH / 20, COLUMN_WIDTH / 30, COLUMN_WIDTH / 40, COLUMN_WIDTH / 60),
    "errors": (
        "front_speed_rel_error",
        "front_max_rel_error",
        "front_aligned_max_rel_error",
        "height_max_rel_error",
    ),
}
"""Default ladder (a/20 .. a/60) and error metrics of ``warpsph study dam_break_dry_2d``."""

SPEED_WINDOW = (1.4, 2.5)
"""T range of the front speed dZ/dT (the primary figure: the raw Z(T) error is mostly a time-origin
offset of the experiment's release, which the speed does not see)."""

MAX_LAG_T = 0.5
"""Largest delay of the experiment's clock tried when aligning the fronts, in T units."""


METRICS = {
    "front_speed_rel_error": Metric(
        "front speed dZ/dT, 1.4 <= T <= 2.5",
        "rel",
        "Martin & Moyce Table 2: {front_speed_experiment:.4g}; computed {front_speed:.4g}",
        0.05,
        "docs/accuracy.md",
    ),
    "front_aligned_max_rel_error": Metric(
        "front Z(T) after the clock delay, worst point",
        "rel",
        "Table 2, delayed {front_lag_T:.3g} in T",
        0.10,
        "validation README",
    ),
    "front_max_rel_error": Metric("front Z(T), raw clock, worst point", "rel", "Table 2"),
    "height_max_rel_error": Metric("column height H(tau), worst point", "rel", "Table 6"),
    "below_ritter": Metric("front behind Ritter's Z = 1 + 2T", "", "the analytic bound"),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """The front speed dZ/dT over 1.4 <= T <= 2.5 against Table 2's (``front_speed_rel_error``,
    |sim / exp - 1|: the primary figure), errors of Z(T) against Martin & Moyce Table 2
    (1 <= T <= 2.5) and of H(tau) against
    Table 6, the Ritter bound, and the front after the delay of the experiment's clock that best
    aligns it (0 <= lag <= 0.5 in T; the gate of a real column takes time to clear), reported
    apart from the raw error. ``figures``: also write Z(T) and H(tau) plots against all the data
    and pressure snapshots at T = 1, 2, 3, 4 beside the run file."""
    from warpsph.analysis import fit_time_lag

    rows, scene = front_and_height(path)
    a = scene.fluids[0].shape.hi[0] - scene.fluids[0].shape.lo[0]
    t, front, eta = rows.T
    big_t, z = t * np.sqrt(2 * G / a), front / a
    tau, h = t * np.sqrt(G / a), eta / (2 * a)
    table2 = read_data("martin_moyce1952_table2_front_n2.csv")
    table6 = read_data("martin_moyce1952_table6_column_height_n2.csv")
    window = (table2["T"] >= 1.0) & (table2["T"] <= min(2.5, big_t.max()))
    z_sim = np.interp(table2["T"][window], big_t, z)
    z_err = z_sim / table2["Z"][window] - 1.0
    lag, aligned = fit_time_lag(big_t, z, table2["T"][window], table2["Z"][window], MAX_LAG_T)
    # the front speed dZ/dT over SPEED_WINDOW: least-squares slopes of the computed Z(T) (every
    # frame in the window) and of Table 2's points in it; free of the time origin's offset
    fast = (big_t >= SPEED_WINDOW[0]) & (big_t <= SPEED_WINDOW[1])
    table = (table2["T"] >= SPEED_WINDOW[0]) & (table2["T"] <= SPEED_WINDOW[1])
    speed = float(np.polyfit(big_t[fast], z[fast], 1)[0]) if fast.sum() >= 2 else math.nan
    speed_exp = float(np.polyfit(table2["T"][table], table2["Z"][table], 1)[0])
    hwin = table6["tau"] <= tau.max()
    h_sim = np.interp(table6["tau"][hwin], tau, h)
    h_err = h_sim / table6["H"][hwin] - 1.0
    out = {
        "front_speed": speed,
        "front_speed_experiment": speed_exp,
        "front_speed_rel_error": abs(speed / speed_exp - 1.0),
        "front_T": table2["T"][window].tolist(),
        "front_Z": z_sim.tolist(),
        "front_max_rel_error": float(np.abs(z_err).max()),
        "front_mean_rel_error": float(np.abs(z_err).mean()),
        "front_lag_T": lag,
        "front_lag_s": lag / np.sqrt(2 * G / a),
        "front_aligned_max_rel_error": float(np.abs(aligned).max()),
        "front_aligned_mean_rel_error": float(np.abs(aligned).mean()),
        "height_max_rel_error": float(np.abs(h_err).max()),
        "height_mean_rel_error": float(np.abs(h_err).mean()),
        "below_ritter": bool(np.all(z <= (1.0 + 2.0 * big_t) * (1.0 + 1e-6))),
    }
    if figures:
        _figures(path, scene, a, (big_t, z), (tau, h), lag)
    return out


def _figures(path, scene, a, front, height, lag):
    from pathlib import Path

    from warpsph.post import plot_lines, render

    path = Path(path)
    series = [
        ("warpsph", *front, "-"),
        (f"warpsph, delayed by ΔT = {lag:.2f}", front[0] + lag, front[1], ":"),
    ]
    for name, label in (
        ("martin_moyce1952_table2_front_n2.csv", "Martin & Moyce, Table 2"),
        ("martin_moyce1952_front_fig3_a2.25in_pysph.csv", "Martin & Moyce, Fig. 3, a = 2.25 in"),
        ("martin_moyce1952_front_fig3_a1.125in_pysph.csv", "Martin & Moyce, Fig. 3, a = 1.125 in"),
        ("koshizuka_oka1996_front_experiment_pysph.csv", "Koshizuka & Oka, experiment"),
        ("koshizuka_oka1996_front_MPS_pysph.csv", "Koshizuka & Oka, MPS"),
    ):
        data = read_data(name)
        keep = data["T"] <= front[0].max() + 0.5
        series.append((label, data["T"][keep], data["Z"][keep], "o" if "MPS" not in name else "x"))
    series.append(("Ritter (bound)", front[0], 1.0 + 2.0 * front[0], "--"))
    plot_lines(
        path.with_name(f"{path.stem}_front.png"), "front", series, "T = t √(2g/a)", "Z = x/a"
    )
    table6 = read_data("martin_moyce1952_table6_column_height_n2.csv")
    keep = table6["tau"] <= height[0].max() + 0.5
    plot_lines(
        path.with_name(f"{path.stem}_height.png"),
        "residual column height",
        [
            ("warpsph", *height, "-"),
            ("Martin & Moyce, Table 6", table6["tau"][keep], table6["H"][keep], "o"),
        ],
        "τ = t √(g/a)",
        "H = η/(2a)",
    )
    render(
        path,
        "pressure",
        list(scene.snapshot_times),
        path.parent,
        window=(-0.005, 6 * a + 0.005, -0.005, 2 * a + 0.01),
    )


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "dam_break_dry_2d", *__import__("sys").argv[1:]]))
