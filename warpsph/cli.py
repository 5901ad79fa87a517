"""Command line: ``warpsph run NAME``, ``warpsph list``.

Exit codes: 0 success, 1 run failure (the run went unstable), 2 usage error (bad option).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

from .scene import SceneError


def scenario_names() -> list:
    from . import scenarios

    return sorted(m.name for m in pkgutil.iter_modules(scenarios.__path__))


def load_scenario(name: str):
    names = scenario_names()
    if name not in names:
        raise SceneError(f"scenario={name!r}: allowed {', '.join(names)}")
    return importlib.import_module(f"warpsph.scenarios.{name}")


def build_scene(
    name: str,
    sets: list,
    dx: float | None = None,
    t_end: float | None = None,
    precision: str | None = None,
):
    """Build scenario ``name``; ``sets`` ("key=value") go to build() where it takes the key,
    else to the scene (``Scene.set``), with the same validation as the Python API."""
    module = load_scenario(name)
    signature = inspect.signature(module.build)
    build_args, scene_sets = {}, []
    pairs = []
    for item in sets:
        if "=" not in item:
            raise SceneError(f"--set {item!r}: allowed key=value")
        pairs.append(item.split("=", 1))
    if dx is not None:
        pairs.append(("dx", str(dx)))
    if t_end is not None:
        pairs.append(("end_time", str(t_end)))
    for key, text in pairs:
        parameter = signature.parameters.get(key)
        if parameter is None:
            scene_sets.append((key, text))
            continue
        kind = type(parameter.default)
        try:
            build_args[key] = kind(text) if kind is not bool else text.lower() in ("1", "true")
        except ValueError:
            raise SceneError(f"{key}={text!r}: allowed a {kind.__name__}") from None
    scene = module.build(**build_args)
    for key, text in scene_sets:
        scene.set(key, text)
    if precision is not None:
        scene.set("precision", precision)
    return scene.validate()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="warpsph", description="Weakly-compressible SPH on NVIDIA Warp (CPU and CUDA)."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="run a scenario and write its HDF5 file",
        description="Run a scenario (see `warpsph list`) and write OUT/NAME.h5.",
    )
    run.add_argument("scenario", help="scenario name, e.g. dam_break_wet_2d")
    run.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default cpu)")
    run.add_argument("--dx", type=float, help="particle spacing [m]")
    run.add_argument("--t-end", type=float, help="end time [s]")
    run.add_argument("--out", default="results", help="output folder (default ./results)")
    run.add_argument("--precision", choices=("float32", "float64"), help="float precision")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario or scene option (repeatable)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument(
        "--no-graph",
        action="store_true",
        help="launch kernels one by one instead of replaying captured graphs",
    )
    sub.add_parser("list", help="list the scenarios")
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "list":
        for name in scenario_names():
            doc = (load_scenario(name).__doc__ or "").strip().splitlines()[0]
            print(f"{name:24s} {doc}")
        return 0
    from .run import run
    from .solver import SimulationError

    try:
        scene = build_scene(args.scenario, args.set, args.dx, args.t_end, args.precision)
        out = Path(args.out) / f"{args.scenario}.h5"
        result = run(
            scene, out=out, device=args.device, quiet=args.quiet, use_graph=not args.no_graph
        )
    except (SceneError, ValueError) as error:
        print(f"warpsph: error: {error}", file=sys.stderr)
        return 2
    except SimulationError as error:
        print(f"warpsph: run failed: {error}", file=sys.stderr)
        return 1
    print(result.summary_line())
    print(f"wrote {result.path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
