"""A model of the MPI solver's scaling to 8 GPUs (issue 19), from measured inputs only.

    python3 benchmarks/mpi_model.py SCALING_2D.json SCALING_3D.json

Inputs (nothing assumed that was not measured, except the two link bandwidths and latencies the
issue names, stated below):
- the H100's step time per particle, delta-plus, from ``docs/data/bench_gpu_issue16.json``
  (NVIDIA H100 80GB HBM3, session 8): 2D at 4 M particles, 3D at 1.26 M;
- the halo: copies a rank receives per step across one cut, measured on 2 CPU ranks by
  ``benchmarks/mpi_scaling.py`` (its ``received_per_step``), scaled to the per-GPU size with the
  cut's area (2D: N^(1/2), 3D: N^(2/3), the same geometry refined);
- bytes per copied particle: the State arrays of the feature set (``kernels.types``), float32,
  as the same runs report them (``state_bytes_per_particle``).

Per step a rank inside the chain exchanges with two neighbours (sends and receives its halo on
both cuts) and joins one reduction of the slots (a few hundred bytes). Exchange time
= bytes / bandwidth + messages x latency; efficiency = t_step(N) / (t_step(N + halo) +
t_exchange) for weak scaling (N per GPU fixed), no overlap of exchange and compute assumed.
The solver as written stages a GPU rank's whole state through the host every step (``.numpy()``
and ``assign``): that path's cost is the third column set (PCIe 4 x16, 25 GB/s each way,
measured-class figure for the H100's host link), not the halo-only exchange the first two model.
"""

import json
import sys
from pathlib import Path

LINKS = {  # effective one-way bandwidth [B/s] and per-message latency [s]
    "NVLink (H100 SXM, 4th gen)": (300e9, 5e-6),
    "25 GB/s network": (25e9, 10e-6),
}
NVLINK = LINKS["NVLink (H100 SXM, 4th gen)"][0]
PCIE = 25e9  # host staging of the whole state, each way [B/s]
GPUS = (1, 2, 4, 8)
PER_GPU = {2: 4_000_000, 3: 1_000_000}  # issue 20's weak-scaling sizes


def h100_seconds_per_particle_step(dim: int) -> float:
    rows = json.loads(Path("docs/data/bench_gpu_issue16.json").read_text())
    case = "dam_break_2d" if dim == 2 else "dam_break_3d"
    picks = [
        r
        for r in rows
        if r["case"] == case and r["formulation"] == "delta-plus" and "H100" in r.get("card", "")
    ]
    best = max(picks, key=lambda r: r["particles"])
    return 1.0 / best["particle_steps_per_s"], best


def halo_per_cut(path: str) -> tuple:
    rows = json.loads(Path(path).read_text())
    world = next(r for r in rows if r["mode"] == "world")
    ranks = world["per_rank"]
    received = sum(r["received_per_step"] for r in ranks) / len(ranks)
    return received, world["particles"], ranks[0]["state_bytes_per_particle"]


def model(dim: int, scaling: str) -> list:
    per_particle, source = h100_seconds_per_particle_step(dim)
    received, particles, state_bytes = halo_per_cut(scaling)
    n = PER_GPU[dim]
    exponent = 0.5 if dim == 2 else 2.0 / 3.0
    out = []
    for gpus in GPUS:
        total = n * gpus
        cut = received * (total / particles) ** exponent  # copies across one cut
        cuts = 0 if gpus == 1 else 2  # an inner rank's two neighbours
        halo = cut * cuts
        t_compute = per_particle * (n + halo)
        bytes_step = halo * state_bytes
        row = {
            "dim": dim,
            "gpus": gpus,
            "particles_per_gpu": n,
            "halo_per_cut": cut,
            "halo_fraction": halo / n,
            "bytes_per_step_per_rank": 2 * bytes_step,  # sent and received
            "t_step_1gpu_ms": per_particle * n * 1e3,
            "source": f"{source['code']} {source['card']} {source['particles']} particles",
        }
        for name, (bandwidth, latency) in LINKS.items():
            messages = 2 * cuts + (0 if gpus == 1 else 2)  # halo send/recv + the reduction
            t_exchange = bytes_step / bandwidth + messages * latency
            row[f"t_exchange_ms [{name}]"] = t_exchange * 1e3
            row[f"efficiency [{name}]"] = per_particle * n / (t_compute + t_exchange)
            row[f"comm_share [{name}]"] = t_exchange / (t_compute + t_exchange)
        staged = 2 * (n + halo) * state_bytes / PCIE if gpus > 1 else 0.0
        row["efficiency [as written: whole state via the host]"] = (
            per_particle * n / (t_compute + staged + bytes_step / NVLINK)
        )
        out.append(row)
    return out


def main() -> None:
    rows = model(2, sys.argv[1]) + model(3, sys.argv[2])
    for row in rows:
        print(json.dumps(row))
    if len(sys.argv) > 3:
        Path(sys.argv[3]).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
