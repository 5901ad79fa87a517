"""The cost of gathering frames to rank 0 (issue 19: one run file written by rank 0).

    mpiexec -n 2 python3 benchmarks/mpi_gather.py SIZE FRAMES [STEPS_PER_FRAME]

The 2D bench dam break of SIZE fluid particles on the ranks; FRAMES gathers, each after
STEPS_PER_FRAME steps (default 10): prints per rank the seconds per gather beside the seconds
per step, and the frame's bytes (the fields every frame of a run file holds).
"""

import json
import sys
import time
import warnings

warnings.simplefilter("ignore")


def main() -> None:
    from mpi4py import MPI

    from warpsph import bench
    from warpsph.runner import Simulation

    size, frames = int(sys.argv[1]), int(sys.argv[2])
    per_frame = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    comm = MPI.COMM_WORLD
    simulation = Simulation(bench.dam_break_2d(size), "cpu", comm=comm)
    solver = simulation.solver
    solver.step(20)
    solver.reset_statistics()
    solver.gathers, solver.gather_seconds = 0, 0.0
    start = time.perf_counter()
    for _ in range(frames):
        solver.step(per_frame)
        solver._gather()
    wall = time.perf_counter() - start
    info = solver.communication()
    fields = simulation.fields()
    frame_bytes = sum(v.nbytes for v in fields.values()) if fields is not None else 0
    rows = comm.gather(info, root=0)
    if comm.Get_rank() != 0:
        return
    out = {
        "particles": simulation.model.particle_count,
        "ranks": comm.Get_size(),
        "frames": frames,
        "steps_per_frame": per_frame,
        "wall_s": wall,
        "frame_bytes": frame_bytes,
        "per_rank": [
            {
                "rank": r["rank"],
                "seconds_per_gather": r["gather_seconds"] / max(r["gathers"], 1),
                "seconds_per_step": (r["step_seconds"] + r["exchange_seconds"])
                / max(r["steps"], 1),
            }
            for r in rows
        ],
    }
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
