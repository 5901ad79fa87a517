"""The distributed path on a GPU (issue 19), in two parts, one JSON line each.

    python3 benchmarks/mpi_gpu_check.py self OUT [DEVICE]
    mpiexec -n 2 python3 benchmarks/mpi_gpu_check.py world OUT [DEVICE]
    python3 benchmarks/mpi_gpu_check.py speed OUT SIZE STEPS [DEVICE]

``self``: the wet-bed dam break (dx = 9 mm, 0.1 s) on one rank (MPI.COMM_SELF), its state (by
id) written to OUT_self.npz. ``world``: the same on two ranks sharing the device (ranks on one
GPU: ``cuda:<local rank mod GPUs>``), compared bit for bit with OUT_self.npz. ``speed``: the
2D bench dam break of SIZE fluid particles, STEPS steps after 20 warm-up steps, on the plain
solver and on the distributed path on one rank (its exchange: the flags read every step, no
neighbour to send to): particle-steps/s of both, the exchange share, host-link bytes per step.
"""

import json
import sys
import time
import warnings

import numpy as np

warnings.simplefilter("ignore")
WARMUP = 20


def check(mode: str, out: str, device: str) -> None:
    from mpi4py import MPI

    from warpsph.catalogue import build_scene
    from warpsph.runner import Simulation

    comm = MPI.COMM_SELF if mode == "self" else MPI.COMM_WORLD
    scene = build_scene("dam_break_wet_2d", [], dx=0.009, t_end=0.1)
    simulation = Simulation(scene, device, comm=comm)
    start = time.perf_counter()
    simulation.solver.advance_to(0.1)
    wall = time.perf_counter() - start
    info = comm.gather(simulation.solver.communication(), root=0)
    fields = simulation.fields()
    if comm.Get_rank() != 0:
        return
    order = np.argsort(fields["id"])
    state = {k: fields[k][order] for k in ("x", "v", "rho", "id")}
    np.savez(f"{out}_{mode}.npz", steps=simulation.steps, **state)
    row = {
        "mode": mode,
        "device": simulation.device,
        "ranks": comm.Get_size(),
        "particles": int(len(state["id"])),
        "steps": int(simulation.steps),
        "wall_s": wall,
        "exchange_share": [r["exchange_share"] for r in info],
        "device_exchange": info[0]["device_exchange"],
        "migrated": sum(r["migrated"] for r in info),
    }
    if mode == "world":
        one = np.load(f"{out}_self.npz")
        same = all(np.array_equal(one[k], state[k]) for k in state)
        row["bit_identical_to_1_rank"] = bool(int(one["steps"]) == row["steps"] and same)
    print(json.dumps(row), flush=True)


def speed(size: int, steps: int, device: str) -> None:
    import warp as wp
    from mpi4py import MPI

    from warpsph import bench
    from warpsph.runner import Simulation

    rows = {}
    for mode in ("plain", "self", "plain", "self"):  # interleaved, the better of two
        scene = bench.dam_break_2d(size)
        comm = MPI.COMM_SELF if mode == "self" else False
        simulation = Simulation(scene, device, comm=comm)
        solver = simulation.solver
        run = solver.step if mode == "self" else simulation.step
        run(WARMUP)
        wp.synchronize()
        if mode == "self":
            solver.reset_statistics()
        start = time.perf_counter()
        run(steps)
        wp.synchronize()
        wall = time.perf_counter() - start
        n = simulation.model.particle_count
        row = {"mode": mode, "device": device, "particles": n, "steps": steps, "wall_s": wall}
        row["particle_steps_per_s"] = n * steps / wall
        if mode == "self":
            info = solver.communication()
            row["exchange_share"] = info["exchange_share"]
            row["link_bytes_per_step"] = info["link_bytes_per_step"]
        if mode not in rows or wall < rows[mode]["wall_s"]:
            rows[mode] = row
        del simulation, solver
    rows["self"]["vs_plain"] = (
        rows["self"]["particle_steps_per_s"] / rows["plain"]["particle_steps_per_s"]
    )
    for row in rows.values():
        print(json.dumps(row), flush=True)


def main() -> None:
    mode, out = sys.argv[1], sys.argv[2]
    if mode == "speed":
        size, steps = int(sys.argv[3]), int(sys.argv[4])
        speed(size, steps, sys.argv[5] if len(sys.argv) > 5 else "cuda:0")
    else:
        check(mode, out, sys.argv[3] if len(sys.argv) > 3 else "cuda:0")


if __name__ == "__main__":
    main()
