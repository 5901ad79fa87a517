"""Small helpers the tests share."""

from warpsph.model import build_model
from warpsph.solver import Solver


def evaluate(scene, device="cpu", until=None, use_graph=True):
    """Build and prepare a solver for ``scene`` and step it to ``until`` (first evaluation only
    when None: the density pass and the forces at t = 0, no motion)."""
    solver = Solver(build_model(scene), device=device, use_graph=use_graph)
    solver.prepare()
    solver.advance_to(until if until is not None else 1e-12)
    return solver


def by_id(fields: dict) -> dict:
    """Fields reordered by particle id (the solver keeps them in cell-sorted order)."""
    import numpy as np

    order = np.argsort(fields["id"], kind="stable")
    return {name: values[order] for name, values in fields.items()}


def small_tank_run(folder, dim):
    """The hydrostatic tank run to 0.02 s with frames 0.01 s apart (3 frames; a force series
    "tank"), 3D at dx = 0.05 m, 2D at its default dx = 0.02 m, through the CLI into ``folder``;
    returns the run file's path (the post-processing tests' shared small run)."""
    from warpsph.cli import main

    argv = ["run", "hydrostatic_tank", "--t-end", "0.02", "--quiet", "--no-report"]
    argv += ["--set", "output_interval=0.01", "--out", str(folder)]
    if dim == 3:
        argv += ["--set", "dim=3", "--dx", "0.05"]
    assert main(argv) == 0
    return folder / "hydrostatic_tank.h5"
