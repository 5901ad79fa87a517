"""The distributed path on a GPU (issue 19): the wet-bed dam break (dx = 9 mm, 0.1 s) on one
rank (MPI.COMM_SELF) and, under ``mpiexec -n 2``, on two ranks sharing the device; each writes
its state (by id) to OUT_MODE.npz, and the 2-rank run prints whether it equals the 1-rank one.

    python3 benchmarks/mpi_gpu_check.py self OUT [DEVICE]
    mpiexec -n 2 python3 benchmarks/mpi_gpu_check.py world OUT [DEVICE]
"""

import sys
import time
import warnings

import numpy as np

warnings.simplefilter("ignore")


def main() -> None:
    from mpi4py import MPI

    from warpsph.catalogue import build_scene
    from warpsph.runner import Simulation

    mode, out = sys.argv[1], sys.argv[2]
    device = sys.argv[3] if len(sys.argv) > 3 else "cuda:0"
    comm = MPI.COMM_SELF if mode == "self" else MPI.COMM_WORLD
    scene = build_scene("dam_break_wet_2d", [], dx=0.009, t_end=0.1)
    simulation = Simulation(scene, device, comm=comm)
    start = time.perf_counter()
    simulation.solver.advance_to(0.1)
    wall = time.perf_counter() - start
    info = simulation.solver.communication()
    fields = simulation.fields()
    if comm.Get_rank() != 0:
        return
    order = np.argsort(fields["id"])
    state = {k: fields[k][order] for k in ("x", "v", "rho", "id")}
    np.savez(f"{out}_{mode}.npz", steps=simulation.steps, **state)
    line = f"{mode}: {simulation.steps} steps on {simulation.device} in {wall:.2f} s, "
    line += f"exchange share {info['exchange_share']:.3f}"
    if mode == "world":
        one = np.load(f"{out}_self.npz")
        same = all(np.array_equal(one[k], state[k]) for k in state)
        line += f"; bit-identical to 1 rank: {same}"
    print(line, flush=True)


if __name__ == "__main__":
    main()
