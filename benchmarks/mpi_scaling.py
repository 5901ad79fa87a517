"""Strong scaling over MPI ranks on this machine's cores (issue 19), outputs off.

    python3 benchmarks/mpi_scaling.py CASE SIZE STEPS [OUT.json]

CASE: ``dam_break_2d`` (SIZE fluid particles) or ``dam_break_3d`` (about SIZE particles), the
cases of ``warpsph bench`` (default preset). Runs, each after 60 warm-up steps, STEPS timed
steps (the best of 3 interleaved repeats) of: the plain solver on 1 CPU thread and on every
core (threads), the distributed path on 1 rank (MPI.COMM_SELF: its exchange costs without any
neighbour), and ``mpiexec -n 2`` (one thread per rank); prints one JSON line per run
(particle-steps/s, the speed-up against the 1-thread plain run, and for the distributed runs
each rank's step and exchange seconds, the exchange share, halo copies received per step,
capacity) and writes them all to OUT.json.

    python3 benchmarks/mpi_scaling.py --worker CASE SIZE STEPS MODE   # one run (internal)
"""

import json
import os
import subprocess
import sys
import time
import warnings

WARMUP = 60  # (the distributed runs' early balance checks, at 20 and 50 steps, within it)
REPEATS = 3


def build(case: str, size: int):
    from warpsph import bench

    return getattr(bench, case)(size)


def worker(case: str, size: int, steps: int, mode: str) -> None:
    warnings.simplefilter("ignore")
    from warpsph.runner import Simulation

    scene = build(case, size)
    comm = False
    threads = 1
    if mode == "plain-cores":
        threads = os.cpu_count()
    elif mode == "self":
        from mpi4py import MPI

        comm = MPI.COMM_SELF
    elif mode == "world":
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    simulation = Simulation(scene, "cpu", threads=threads, comm=comm)
    solver = simulation.solver
    solver.step(WARMUP) if comm is not False else simulation.step(WARMUP)
    reset = getattr(solver, "communication", None)
    if reset is not None:
        solver.reset_statistics()
    start = time.perf_counter()
    if comm is not False:
        solver.step(steps)
    else:
        simulation.step(steps)
    wall = time.perf_counter() - start
    n = simulation.model.particle_count
    row = {
        "case": case,
        "size": size,
        "mode": mode,
        "particles": n,
        "fluid_particles": simulation.model.fluid_count,
        "steps": steps,
        "wall_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "threads": simulation.threads,
    }
    if reset is not None:
        from mpi4py import MPI

        wall = comm.allreduce(wall, op=MPI.MAX)  # (the slowest rank's)
        ranks = comm.gather(solver.communication(), root=0)
        if comm.Get_rank() != 0:
            return
        row["wall_s"] = wall
        row["particle_steps_per_s"] = n * steps / wall
        row["ranks"] = len(ranks)
        row["per_rank"] = ranks
        row["exchange_share_max"] = max(r["exchange_share"] for r in ranks)
    print(json.dumps(row), flush=True)


def main() -> None:
    case, size, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    out = sys.argv[4] if len(sys.argv) > 4 else None
    from warpsph.cli import _mpiexec

    best = {}
    me = [sys.executable, __file__, "--worker", case, str(size), str(steps)]
    modes = (("plain", 1), ("plain-cores", 1), ("self", 1), ("world", 2))
    for repeat in range(REPEATS):  # interleaved, the best of each (a shared machine's noise)
        for mode, ranks in modes:
            command = me + [mode]
            if ranks > 1:
                command = [_mpiexec(), "-n", str(ranks), *command]
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                print(done.stderr[-2000:], file=sys.stderr)
                raise SystemExit(done.returncode)
            row = json.loads(done.stdout.strip().splitlines()[-1])
            row["repeat"] = repeat
            if mode not in best or row["wall_s"] < best[mode]["wall_s"]:
                best[mode] = row
    rows = [best[mode] for mode, _ in modes]
    for row in rows:
        row["speedup_vs_1_thread"] = row["particle_steps_per_s"] / rows[0]["particle_steps_per_s"]
        print(json.dumps({k: v for k, v in row.items() if k != "per_rank"}), flush=True)
    if out is not None:
        with open(out, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    if sys.argv[1] == "--worker":
        worker(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
    else:
        main()
