"""``warpsph study``: error against run time over a ladder of resolutions and across variants.

A scenario takes part by defining ``report(path, figures=True) -> dict`` (its comparison with
reference data) and ``STUDY = {"dx": (coarse, ..., fine), "errors": (metric, ...)}``: the
default ladder and the error metrics (keys of the report, smaller is better) that the study
tabulates, plots and fits. The observed order of a metric is the least-squares slope of
log(error) against log(dx) over the levels of one variant.
"""

from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import numpy as np

from .catalogue import build_scene, load_scenario, scenario_label
from .errors import require
from .runfile import RunFile
from .scene import SceneError
from .solver import check_device
from .tables import dumps, write_text_atomic

RUN_COLUMNS = (
    "variant",
    "dx",
    "status",
    "device",
    "precision",
    "particles",
    "fluid_particles",
    "steps",
    "t_reached",
    "wall_s",
    "compile_s",
    "particle_steps_per_s",
)


def parse_variants(items: list) -> list:
    """``["kernel=wendland_c2,cubic_spline", "density=continuity,shepard"]`` -> the product of
    the axes as [(label, [("kernel", "cubic_spline"), ...]), ...]; no items: one default."""
    axes = []
    for item in items:
        if "=" not in item:
            raise SceneError(f"--vary {item!r}: allowed KEY=VALUE1,VALUE2,...")
        key, text = item.split("=", 1)
        values = [v.strip() for v in text.split(",") if v.strip()]
        if not values:
            raise SceneError(f"--vary {item!r}: allowed KEY=VALUE1,VALUE2,...")
        axes.append([(key.strip(), v) for v in values])
    variants = []
    for combination in itertools.product(*axes):
        label = " ".join(f"{k}={v}" for k, v in combination) or "default"
        variants.append((label, list(combination)))
    return variants


def ladder(module, dxs=None, levels=None) -> list:
    """The dx values of a study: ``dxs`` if given, else the scenario's default ladder (its first
    ``levels`` entries, coarse to fine)."""
    if dxs:
        values = sorted(dxs, reverse=True)
    else:
        default = getattr(module, "STUDY", {}).get("dx")
        if not default:
            raise SceneError("--dx: required (this scenario has no default study ladder)")
        values = list(default)
        if levels is not None:
            if not 2 <= levels <= len(default):
                raise SceneError(f"--levels={levels}: allowed 2..{len(default)}")
            values = values[:levels]
    for dx in values:
        if not (math.isfinite(dx) and dx > 0):
            raise SceneError(f"--dx={dx}: allowed positive numbers")
    return values


def observed_order(dxs, errors) -> float:
    """Slope of log(error) against log(dx) (NaN with fewer than two positive errors)."""
    pairs = [(d, e) for d, e in zip(dxs, errors) if e is not None and math.isfinite(e) and e > 0]
    if len(pairs) < 2 or len({d for d, _ in pairs}) < 2:
        return float("nan")
    d, e = np.log(np.array(pairs)).T
    return float(np.polyfit(d, e, 1)[0])


def run_study(
    name: str,
    dxs=None,
    levels=None,
    vary=(),
    sets=(),
    t_end=None,
    device="cpu",
    out="results/study",
    echo=print,
    threads=None,
    overwrite=False,
) -> dict:
    """Run scenario (or scene file) ``name`` at each dx of the ladder for each variant, on
    ``device`` with ``threads`` CPU threads (None: the solver's default); write
    NAME_study.csv, NAME_study.json (rows and fitted orders) and NAME_study.png (error vs wall
    time). Every scene, device and run file is checked before the first run: a run file of the
    study already in ``out`` is refused unless ``overwrite``."""
    from .errors import SimulationError
    from .model import build_model
    from .runner import run

    module = load_scenario(name)
    stem = scenario_label(name)  # the scenario's name, or a scene file's stem
    if not hasattr(module, "report"):
        raise SceneError(f"scenario={name!r}: allowed a scenario with reference data (a report)")
    errors = tuple(getattr(module, "STUDY", {}).get("errors", ()))
    if not errors:
        raise SceneError(f"scenario={name!r}: allowed a scenario that names its study errors")
    values = ladder(module, dxs, levels)
    variants = parse_variants(list(vary))
    out = Path(out)
    for label, settings in variants:  # every scene, device and file, before the first run
        check_device(dict(settings).get("device", device), "device")
        for dx in values:
            build_model(_scene_for(name, sets, settings, dx, t_end))
            path = out / f"{stem}_{_slug(label)}_dx{dx:.6g}.h5"
            require(
                overwrite or not path.exists(),
                "out",
                str(out),
                f"a folder without this study's run files ({path.name} exists: pass "
                f"--overwrite, or choose another --out)",
            )
    out.mkdir(parents=True, exist_ok=True)
    from .distributed import world

    comm = world()  # under mpiexec: the runs dealt out over the ranks, one at a time each
    rank, size = (0, 1) if comm is None else (comm.Get_rank(), comm.Get_size())
    cases = [(label, settings, dx) for label, settings in variants for dx in values]
    rows = []
    for number, (label, settings, dx) in enumerate(cases):
        if number % size != rank:
            continue
        run_device = dict(settings).get("device", device)
        scene = _scene_for(name, sets, settings, dx, t_end)
        path = out / f"{stem}_{_slug(label)}_dx{dx:.6g}.h5"
        row = {"variant": label, "dx": dx, "precision": scene.precision}
        try:
            result = run(
                scene,
                out=path,
                overwrite=overwrite,
                device=_rank_device(run_device, comm),
                threads=threads if comm is None else _rank_threads(threads, comm),
                quiet=True,
                metadata={"scenario": stem},
                comm=False,  # (each run whole on its rank)
            )
            row["status"] = "ok"
        except SimulationError as error:
            result = None
            row["status"] = "unstable"
            echo(f"  {label} dx={dx:.6g}: unstable: {error}")
        summary = RunFile(path).summary if path.is_file() else None
        if summary is not None:  # run() writes it after a failure too
            row.update(
                device=summary["device"],
                particles=summary["particles"],
                fluid_particles=summary["fluid_particles"],
                steps=summary["steps"],
                wall_s=summary["wall_seconds"],
                compile_s=summary["compile_seconds"],
                particle_steps_per_s=summary["particle_steps_per_second"],
                t_reached=summary["final_time"],
            )
        if result is not None or getattr(module, "REPORTS_STOPPED_RUNS", False):
            # a stopped run is measured where the scenario's report can (up to the failure)
            metrics = module.report(path, figures=False)
            for key in errors:
                row[key] = metrics.get(key)
        row["rank"] = rank
        rows.append((number, row))
        echo(_row_text(row, errors))
    if comm is not None:  # every rank's rows to rank 0, which writes the files
        gathered = comm.gather(rows, root=0)
        if rank != 0:
            return {"rows": [], "orders": {}, "files": {}}
        rows = [row for part in gathered for row in part]
    rows = [row for _, row in sorted(rows, key=lambda item: item[0])]
    finished = [r for r in rows if r["status"] == "ok"]  # orders from whole runs only
    orders = {
        label: {
            key: observed_order(
                [r["dx"] for r in finished if r["variant"] == label],
                [r.get(key) for r in finished if r["variant"] == label],
            )
            for key in errors
        }
        for label, _ in variants
    }
    files = {
        "csv": _write_csv(out / f"{stem}_study.csv", rows, errors),
        "json": out / f"{stem}_study.json",
        "png": _plot(out / f"{stem}_study.png", stem, rows, errors, orders),
    }
    document = {"scenario": stem, "errors": errors, "rows": rows, "orders": orders}
    write_text_atomic(files["json"], dumps(document, indent=2) + "\n")
    echo(table(rows, errors, orders))
    return {"rows": rows, "orders": orders, "files": files}


def _rank_device(device: str, comm) -> str:
    """A study rank's device: ``cuda`` spread over the node's GPUs by local rank."""
    if comm is None:
        return device
    from .distributed import local_device

    return local_device(device, comm)


def _rank_threads(threads, comm):
    """A study rank's CPU threads: the node's cores shared by its ranks (unless given)."""
    if threads is not None:
        return threads
    from .distributed import _shared_type
    from .solver import available_cores

    return max(1, available_cores() // comm.Split_type(_shared_type()).Get_size())


def _scene_for(name, sets, settings, dx, t_end):
    extra = [f"{k}={v}" for k, v in settings if k != "device"]
    return build_scene(name, [*sets, *extra], dx=dx, t_end=t_end)


def _slug(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-." else "_" for c in label)


def _row_text(row, errors) -> str:
    if "steps" not in row:
        return f"  {row['variant']} dx={row['dx']:.6g}: {row['status']}"
    metrics = "  ".join(f"{k}={_fmt(row.get(k))}" for k in errors)
    status = "" if row["status"] == "ok" else f" ({row['status']} at t = {row['t_reached']:.4g} s)"
    return (
        f"  {row['variant']} dx={row['dx']:.6g}: {row['particles']} particles, {row['steps']} "
        f"steps, {row['wall_s']:.1f} s (+{row['compile_s']:.1f} s compile){status}  {metrics}"
    )


def _fmt(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.4g}"


def table(rows, errors, orders) -> str:
    """The study as a Markdown table, then the fitted orders."""
    head = ["variant", "dx [m]", "status", "particles", "steps", "t reached [s]", "wall [s]"]
    head += ["compile [s]", *errors]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        cells = [r["variant"], f"{r['dx']:.6g}", r["status"]]
        if "steps" in r:  # finished, or stopped by the health monitor with its summary
            cells += [str(r["particles"]), str(r["steps"]), f"{r['t_reached']:.4g}"]
            cells += [f"{r['wall_s']:.1f}", f"{r['compile_s']:.1f}"]
            cells += [_fmt(r.get(k)) for k in errors]
        else:
            cells += ["-"] * (len(head) - 3)
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("observed order (slope of log error vs log dx; finished runs only):")
    for label, by_key in orders.items():
        text = ", ".join(f"{k} {_fmt(v)}" for k, v in by_key.items())
        lines.append(f"  {label}: {text}")
    return "\n".join(lines)


def _write_csv(file, rows, errors) -> Path:
    with open(file, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([*RUN_COLUMNS, *errors])
        for r in rows:
            writer.writerow([_cell(r.get(c)) for c in (*RUN_COLUMNS, *errors)])
    return Path(file)


def _cell(value):
    if value is None:
        return ""
    return f"{value:.6g}" if isinstance(value, float) else value


def _plot(file, name, rows, errors, orders) -> Path:
    """One panel per error metric: error against wall time (log-log), a line per variant, each
    point labelled with its dx, the fitted order in the legend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        1, len(errors), figsize=(5.2 * len(errors), 4.2), dpi=120, squeeze=False
    )
    for ax, key in zip(axes[0], errors):
        for label in orders:
            pts = [
                (r["wall_s"], r[key], r["dx"])
                for r in rows
                if r["variant"] == label
                and r["status"] == "ok"
                and r.get(key) is not None
                and math.isfinite(r[key])
                and r[key] > 0
            ]
            if not pts:
                continue
            wall, err, dx = zip(*pts)
            order = orders[label][key]
            text = f"{label} (order {order:.2f})" if math.isfinite(order) else label
            ax.loglog(wall, err, "o-", label=text)
            for w, e, d in pts:
                ax.annotate(f"dx={d:.3g}", (w, e), textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel("wall time [s] (compilation excluded)")
        ax.set_ylabel(key)
        ax.set_title(f"{name}: {key}")
        ax.grid(alpha=0.3, which="both")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(file)
    plt.close(fig)
    return Path(file)
