"""A small case for the MPI tests (tests/test_distributed.py), run in one process or under
``mpiexec -n N``:

    python tests/mpi_case.py CASE MODE OUT.npz [T_END]

CASE: ``wet_bed`` (the wet-bed dam break at dx = 9 mm, default preset), ``tank`` (the
hydrostatic tank at dx = 0.02 m: its probes at the centre, on the cut, and its force),
``floating`` (the floating box, all three degrees of freedom free, in a 1 m tank: the body
moved by forces reduced over ranks) or ``moving_vortices``
(the Taylor-Green vortex in its periodic 1 m box, dx = 0.04 m, carried at U = 4 m/s along x: in
0.25 s every particle travels 0.75-1.25 m, more than a 2-rank slab is wide, so each crosses a
cut and comes back as a halo copy). MODE: ``plain`` (the one-process solver), ``self`` (the
distributed path on one rank, MPI.COMM_SELF), ``world`` (MPI.COMM_WORLD, under mpiexec), and
``world-rebalance`` (the same, checking the balance every 10 steps with a 0.2 % tolerance),
``world-device`` (the exchange's row moves by device kernels, a GPU rank's path, on the CPU).
Writes the final state (sorted by id), the steps, the probe and force series
(``series:GROUP:NAME``) and, for the distributed modes, every rank's
``communication()`` summed (migrants, re-balances, re-allocations) to OUT.npz (rank 0).
"""

import sys
import warnings

import numpy as np

warnings.simplefilter("ignore")


def build(case: str, t_end: float):
    from warpsph.catalogue import build_scene
    from warpsph.model import build_model

    if case == "wet_bed":
        scene = build_scene("dam_break_wet_2d", [], dx=0.009, t_end=t_end)
        return scene, build_model(scene)
    if case == "tank":
        scene = build_scene("hydrostatic_tank", [], dx=0.02, t_end=t_end)
        return scene, build_model(scene)
    if case == "floating":
        scene = build_scene("floating_box_2d", ["width=1.0", "free=true"], dx=0.01, t_end=t_end)
        return scene, build_model(scene)
    if case == "moving_vortices":
        scene = build_scene("taylor_green_2d", ["sound_speed=40"], dx=0.04, t_end=t_end)
        model = build_model(scene)
        model.velocities[:, 0] += 4.0  # Galilean: the vortices carried along x
        return scene, model
    raise SystemExit(f"unknown case {case}")


def main() -> None:
    case, mode, out = sys.argv[1:4]
    t_end = float(sys.argv[4]) if len(sys.argv) > 4 else 0.25
    scene, model = build(case, t_end)
    from warpsph.runner import Simulation

    if mode == "plain":
        simulation = Simulation(scene, "cpu", threads=1, model=model, comm=False)
        comm = None
    else:
        from mpi4py import MPI

        from warpsph.distributed import DistributedSolver

        comm = MPI.COMM_SELF if mode == "self" else MPI.COMM_WORLD
        simulation = Simulation(scene, "cpu", threads=1, model=model, comm=comm)
        if mode == "world-rebalance":
            simulation.solver = DistributedSolver(
                model, comm, "cpu", threads=1, rebalance_tolerance=0.002, rebalance_interval=10
            )
        if mode == "world-device":
            simulation.solver = DistributedSolver(
                model, comm, "cpu", threads=1, device_exchange=True, rebalance_interval=10
            )
    simulation.solver.advance_to(t_end)
    fields = simulation.fields()
    series = {
        f"series:{group}:{name}": np.concatenate(rows) if isinstance(rows, list) else rows
        for (group, name), rows in simulation.solver.take_series().items()
    }
    extra = {}
    if comm is not None:
        info = simulation.solver.communication()
        totals = comm.gather(info, root=0)
        if comm.Get_rank() != 0:
            return
        for key in ("migrated", "rebalances", "reallocations"):
            extra[key] = sum(t[key] for t in totals) if key == "migrated" else totals[0][key]
    order = np.argsort(fields["id"], kind="stable")
    arrays = {k: v[order] for k, v in fields.items()}
    np.savez(out, steps=simulation.steps, time=simulation.time, **arrays, **extra, **series)


if __name__ == "__main__":
    main()
