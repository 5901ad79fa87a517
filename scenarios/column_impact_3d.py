"""Seed case B: 3D dam break onto a square column; streamwise force vs Yeh & Petroff.

Tank 1.6 x 0.61 x 0.75 m (x along the flow, y across, z up), water 0.4 x 0.61 x 0.3 m behind a
gate at x = 0.4 m removed at t = 0, a wet bed ``bed_depth`` deep downstream (0.01 m; it needs
dx <= bed_depth to hold a particle layer, so coarser runs have a dry bed), a 0.12 x 0.12 m
column through the full height at x in [0.90, 1.02], y in [0.25, 0.37]. Tank and column are
boundary particles (Adami); the force of the fluid on the column is recorded every step. The
column may come from a triangle-mesh file instead (``column_stl``): ``builtin-stl`` loads the
shipped ``data/column.stl`` (the same column as a mesh: the same particles, the same force).
Q1 = 0.5 (quadratic artificial viscosity), the formulation's advice for violent, impact-like
flows. The health monitor's wall-gap check is off (monitor_wall_gap = 0): at every dx from 0.03
to 0.01 m, with Q1 = 0.05, 0.2 or 0.5, it stops the run between t = 0.31 and 0.62 s with a fluid
particle within 0.1 dx of a wall particle — drawn onto a corner of the column by the suction of
the separating flow, or a jet landing behind it — while the runs continued without the check
stay finite and follow the measured force (docs/validation.md).
References: Gomez-Gesteira & Dalrymple 2004; Raad & Bidoae 2005 (two digitisations of the
measured force, ../shared/validation/column_impact_yeh_petroff/).
"""

import math
from pathlib import Path

import numpy as np

from warpsph import Box, Fluid, Scene, SolidBox, Tank
from warpsph.errors import require
from warpsph.geometry import Mesh
from warpsph.metrics import Metric

TANK = (1.6, 0.61, 0.75)
WATER = (0.4, 0.61, 0.3)
COLUMN_LO = (0.90, 0.25)
COLUMN_HI = (1.02, 0.37)
G = 9.81
COLUMN_STL = Path(__file__).parent / "data" / "column.stl"
"""The column as a closed mesh, 0.12 x 0.12 x 0.75 m from the origin (ASCII STL)."""
BUILTIN_STL = "builtin-stl"
"""``column_stl`` value that selects ``COLUMN_STL``."""
DATA = "column_impact_yeh_petroff"
ONSET_FORCE = 2.0
"""Force [N] whose first crossing marks the impact onset, computed and measured alike."""
EXPERIMENT_ONSET = 0.34
"""Impact onset of the digitised experiment [s] in its own time base (README of the data)."""


def build(
    dx: float = 0.02,
    bed_depth: float = 0.01,
    end_time: float = 2.0,
    tank_height: float = TANK[2],
    q1: float = 0.5,
    q2: float = 0.0,
    column_stl: str = "",
) -> Scene:
    """The tank, the water behind the gate (removed at t = 0), the wet bed around the column, and
    the column, whose force is recorded.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; 0.01 to 0.03 in the study ladder.
        bed_depth [m]: depth of the still water downstream of the gate. Allowed: >= 0; a bed only
            where >= dx (coarser: dry).
        end_time [s]: simulated time. Allowed: > 0 (the measurements cover 0 to 2 s).
        tank_height [m]: height of the tank walls and of the built-in column (a mesh column
            keeps its own). Allowed: > 0.3 (above the water).
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
        column_stl: the column from a closed triangle-mesh file (STL, OBJ, PLY, ... in metres,
            z up; needs trimesh: pip install -e ".[mesh]"), hollow like the built-in one, its
            bounding box's lower corner placed at the column's (0.90, 0.25, 0) m, its own height;
            the wet bed leaves out its bounding box. builtin-stl: the shipped data/column.stl,
            the built-in column as a mesh (the same particles). Allowed: "" (the built-in box),
            builtin-stl, or a mesh file's path.
    """
    water = Fluid.water(max_speed=2.5 * (G * WATER[2]) ** 0.5, q1=q1, q2=q2)
    scene = Scene(
        dim=3,
        dx=dx,
        end_time=end_time,
        output_interval=0.02,
        gravity=(0.0, 0.0, -G),
        monitor_wall_gap=0.0,
    )
    width = math.floor(TANK[1] / dx + 1e-6) * dx  # the tank's inside on its lattice
    if column_stl:
        file = COLUMN_STL if column_stl == BUILTIN_STL else Path(column_stl).expanduser()
        require(
            file.is_file(),
            "column_stl",
            column_stl,
            f'"" (the built-in box), {BUILTIN_STL}, or an existing mesh file',
        )
        column = Mesh.placed(file, (*COLUMN_LO, 0.0), hollow=True)
        (x0, y0, _), (x1, y1, _) = column.lo, column.hi
    else:
        column = SolidBox((*COLUMN_LO, 0.0), (*COLUMN_HI, tank_height))
        (x0, y0), (x1, y1) = COLUMN_LO, COLUMN_HI
    scene.add_fluid(water, Box((0.0, 0.0, 0.0), (WATER[0], width, WATER[2])))
    if bed_depth >= dx:
        length = math.floor(TANK[0] / dx + 1e-6) * dx
        for lo, hi in (  # the bed around the column
            ((WATER[0], 0.0), (x0, width)),
            ((x1, 0.0), (length, width)),
            ((x0, 0.0), (x1, y0)),
            ((x0, y1), (x1, width)),
        ):
            scene.add_fluid(water, Box((*lo, 0.0), (*hi, bed_depth)))
    scene.add_walls(Tank((0.0, 0.0, 0.0), (TANK[0], TANK[1], tank_height)), name="tank")
    scene.add_wall(column, name="column", record_force=True)
    return scene


STUDY = {
    "dx": (0.03, 0.025, 0.02, 0.0125, 0.01),
    "errors": ("peak_rel_error", "plateau_early_rel_error", "plateau_late_rel_error"),
}
"""Default ladder and error metrics of ``warpsph study column_impact_3d``."""


def measured_force(bin_width: float = 0.02):
    """Both digitisations merged and binned: (bin centres [s], mean force [N], per-source
    binned (t, F)) in the experiment's time base."""
    from warpsph.analysis import read_reference, reference_file

    sources = {}
    for name, label in (
        ("yeh_petroff_force_anuga_for_exp.csv", "Yeh & Petroff (ANUGA digitisation)"),
        ("yeh_petroff_force_raad_bidoae2005_fig18_pysph.csv", "Yeh & Petroff (Raad & Bidoae)"),
    ):
        data = read_reference(reference_file(DATA, name))
        sources[label] = bin_series(data["t_s"], data["F_N"], bin_width)
    t = np.concatenate([s[0] for s in sources.values()])
    f = np.concatenate([s[1] for s in sources.values()])
    centres, mean = bin_series(t, f, bin_width)
    return centres, mean, sources


def bin_series(t, f, width: float):
    """Mean of scattered samples per bin of ``width`` [s] (empty bins dropped)."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    index = np.floor(t / width).astype(int)
    bins = np.unique(index)
    return (bins + 0.5) * width, np.array([f[index == b].mean() for b in bins])


def onset(t, f, level: float = ONSET_FORCE) -> float:
    """First time the (binned) force exceeds ``level`` [N] (NaN if never)."""
    above = np.flatnonzero(np.asarray(f) > level)
    return float(t[above[0]]) if len(above) else float("nan")


def force_metrics(t, f) -> dict:
    """Peak force and time, means over 0.5-0.8 s and 0.8-1.1 s, minimum and its time in
    1.3-1.8 s, of a force series in the experiment's time base."""
    t, f = np.asarray(t), np.asarray(f)

    def window(lo, hi):
        return (t >= lo) & (t <= hi)

    out = {}
    k = int(np.argmax(f))
    out["peak_N"], out["peak_t"] = float(f[k]), float(t[k])
    for key, (lo, hi) in (("plateau_early_N", (0.5, 0.8)), ("plateau_late_N", (0.8, 1.1))):
        m = window(lo, hi)
        out[key] = float(f[m].mean()) if m.any() else float("nan")
    m = window(1.3, 1.8)
    if m.any():
        j = int(np.argmin(np.where(m, f, np.inf)))
        out["minimum_N"], out["minimum_t"] = float(f[j]), float(t[j])
    else:
        out["minimum_N"] = out["minimum_t"] = float("nan")
    return out


def computed_force(path):
    """(t [s], streamwise force fx [N], total |F| [N]) of the column, every step."""
    from warpsph import RunFile

    series = RunFile(path).series("column", group="force")
    t = series["t"]
    force = np.column_stack([series[c] for c in ("Fx", "Fy", "Fz")])
    return t, force[:, 0], np.linalg.norm(force, axis=1)


METRICS = {
    "peak_rel_error": Metric(
        "peak streamwise force",
        "rel",
        "measured {peak_N_experiment:.3g} N; computed {peak_N:.3g} N",
        0.20,
        "validation README",
    ),
    "plateau_early_rel_error": Metric(
        "plateau 0.5-0.8 s",
        "rel",
        "measured {plateau_early_N_experiment:.3g} N; computed {plateau_early_N:.3g} N",
        0.15,
        "validation README",
    ),
    "plateau_late_rel_error": Metric(
        "plateau 0.8-1.1 s",
        "rel",
        "measured {plateau_late_N_experiment:.3g} N; computed {plateau_late_N:.3g} N",
        0.15,
        "validation README",
    ),
    "peak_time_error_s": Metric(
        "peak time after onset alignment",
        "s",
        "measured {peak_t_experiment:.3g} s",
        0.03,
        "validation README",
    ),
    "minimum_time_error_s": Metric(
        "negative lobe time",
        "s",
        "measured {minimum_t_experiment:.3g} s",
        0.03,
        "validation README",
    ),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True, bin_width: float = 0.02) -> dict:
    """Computed streamwise force on the column against the binned measurements.

    Time alignment: both series are binned (``bin_width``) and the computed one is shifted so
    that its onset (first bin above 2 N) falls on the measured onset; the shift is reported.
    Metrics of the computed (aligned) and measured series: peak and its time, plateau means
    over 0.5-0.8 s and 0.8-1.1 s, minimum and its time in 1.3-1.8 s, and the relative errors.
    ``figures``: also write the force plot and a 3D snapshot at the computed peak."""
    t, fx, _ = computed_force(path)
    tc, fc = bin_series(t, fx, bin_width)
    te, fe, sources = measured_force(bin_width)
    shift = onset(te, fe) - onset(tc, fc)
    if not math.isfinite(shift):
        shift = 0.0  # the wave has not reached the column: compare unshifted
    computed = force_metrics(tc + shift, fc)
    measured = force_metrics(te, fe)
    out = {"time_shift_s": shift, "onset_computed_s": onset(tc, fc), "bin_width_s": bin_width}
    for key, value in computed.items():
        out[f"{key}"] = value
        out[f"{key}_experiment"] = measured[key]
    for key in ("peak", "plateau_early", "plateau_late"):
        out[f"{key}_rel_error"] = abs(computed[f"{key}_N"] / measured[f"{key}_N"] - 1.0)
    out["peak_time_error_s"] = computed["peak_t"] - measured["peak_t"]
    out["minimum_time_error_s"] = computed["minimum_t"] - measured["minimum_t"]
    out["max_force_N"] = float(np.nanmax(fx)) if len(fx) else float("nan")
    if figures:
        _figures(path, (t + shift, fx), (tc + shift, fc), sources, shift, out["peak_t"] - shift)
    return out


def _figures(path, raw, binned, sources, shift, peak_time):
    from warpsph.post import plot_lines, render

    path = Path(path)
    lines = [
        ("warpsph (every step)", *raw, "-"),
        ("warpsph (binned)", *binned, "k-"),
    ]
    lines += [(label, t, f, "o") for label, (t, f) in sources.items()]
    plot_lines(
        path.with_name(f"{path.stem}_force.png"),
        f"streamwise force on the column (computed shifted by {shift:+.3f} s onto the "
        f"measured onset)",
        lines,
        "t [s] (experiment's time base)",
        "F_x [N]",
    )
    render(path, "velocity", [peak_time], path.parent)


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "column_impact_3d", *__import__("sys").argv[1:]]))
