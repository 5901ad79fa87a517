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
