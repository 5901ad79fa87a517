"""A model of the MPI solver's scaling to 8 GPUs (issue 19), from measured inputs only.

    python3 benchmarks/mpi_model.py SCALING_2D.json SCALING_3D.json [OUT.json]

Inputs (nothing assumed that was not measured, except the two link bandwidths and latencies the
issue names, stated below):
- the H100's step time per particle, delta-plus, from ``docs/data/bench_gpu_issue16.json``
  (NVIDIA H100 80GB HBM3, session 8, code d24177d): 2D at 0.5-16 M particles, 3D at 0.58-2.6 M,
  interpolated in log N at the per-GPU size (held at the nearest end outside the measured
  range);
- the halo: copies a rank receives per step across one cut, measured on 2 CPU ranks by
  ``benchmarks/mpi_scaling.py`` (its ``received_per_step``), scaled to the per-GPU size with the
  cut's area (2D: N^(1/2), 3D: N^(2/3), the same geometry refined);
- bytes per copied particle: the State arrays of the feature set (``kernels.types``), float32,
  as the same runs report them (``state_bytes_per_particle``).

Two scalings: weak (issue 20's sizes per GPU: 2D 4 M, 3D 1 M, on 1-8 GPUs) and strong (a
fixed total, 2D 32 M and 3D 16 M, split over 1-8 GPUs). Per step a rank inside the chain
exchanges with two neighbours (sends and receives its halo on both cuts) and joins one
reduction of the slots (a few hundred bytes). Exchange time = bytes / bandwidth + messages x
latency; with t(n) = n x the H100's time per particle-step at n (a small share's lower GPU
occupancy counts), the step on g GPUs is t(N/g + halo) + t_exchange, and the efficiency is the
ideal step (weak: t(N_1); strong: t(N) / g) over it; no overlap of exchange and compute assumed.
The first two column sets are the exchange's data alone (device buffers straight onto the link:
CUDA-aware MPI). The solver as written plans the exchange on the device but moves the rows
through the host and makes ~60 small host round trips a step (slots, flags, rows): the third
set adds what that measured on the H100 (``docs/data/mpi_gpu_h100.jsonl``: the distributed path
on one rank against the plain solver, 1 M particles 2D: the per-step overhead, taken as fixed)
and the rows' two PCIe crossings (25 GB/s each way, the H100's host link class) before the
25 GB/s network.
"""

import json
import sys
from pathlib import Path

import numpy as np

LINKS = {  # effective one-way bandwidth [B/s] and per-message latency [s]
    "NVLink (H100 SXM, 4th gen)": (300e9, 5e-6),
    "25 GB/s network": (25e9, 10e-6),
}
PCIE = 25e9  # a row's crossing of the host link, each way [B/s]
GPUS = (1, 2, 4, 8)
PER_GPU = {2: 4_000_000, 3: 1_000_000}  # issue 20's weak-scaling sizes
TOTAL = {2: 32_000_000, 3: 16_000_000}  # strong scaling (issue 20: 3D 16 M)


def h100_rows(dim: int) -> list:
    rows = json.loads(Path("docs/data/bench_gpu_issue16.json").read_text())
    case = "dam_break_2d" if dim == 2 else "dam_break_3d"
    picks = [
        r
        for r in rows
        if r["case"] == case
        and r["formulation"] == "delta-plus"
        and "H100" in r.get("card", "")
        and r["code"].startswith("d24177d")
    ]
    return sorted(picks, key=lambda r: r["particles"])


def seconds_per_particle_step(rows: list, n: float) -> float:
    """The H100's measured time per particle-step at n particles, interpolated in log n."""
    logs = np.log([r["particles"] for r in rows])
    cost = np.log([1.0 / r["particle_steps_per_s"] for r in rows])
    return float(np.exp(np.interp(np.log(n), logs, cost)))


def host_overhead_seconds() -> float:
    """The distributed path's per-step cost beyond the plain solver's on one H100 rank (no
    neighbour): (t_self - t_plain) / steps, from docs/data/mpi_gpu_h100.jsonl."""
    rows = [
        json.loads(line)
        for line in Path("docs/data/mpi_gpu_h100.jsonl").read_text().split("\n")
        if line
    ]
    plain = next(r for r in rows if r["mode"] == "plain")
    self_ = next(r for r in rows if r["mode"] == "self" and "particle_steps_per_s" in r)
    return (self_["wall_s"] - plain["wall_s"]) / plain["steps"]


def halo_per_cut(path: str) -> tuple:
    rows = json.loads(Path(path).read_text())
    world = next(r for r in rows if r["mode"] == "world")
    ranks = world["per_rank"]
    received = sum(r["received_per_step"] for r in ranks) / len(ranks)
    return received, world["particles"], ranks[0]["state_bytes_per_particle"]


def model(dim: int, scaling: str, kind: str) -> list:
    """Rows for 1-8 GPUs; kind "weak" (PER_GPU per GPU) or "strong" (TOTAL split)."""
    rows = h100_rows(dim)
    received, particles, state_bytes = halo_per_cut(scaling)
    exponent = 0.5 if dim == 2 else 2.0 / 3.0
    one = PER_GPU[dim] if kind == "weak" else TOTAL[dim]
    t_one = seconds_per_particle_step(rows, one) * one
    out = []
    for gpus in GPUS:
        total = PER_GPU[dim] * gpus if kind == "weak" else TOTAL[dim]
        n = total / gpus
        cut = received * (total / particles) ** exponent  # copies across one cut
        cuts = 0 if gpus == 1 else 2  # an inner rank's two neighbours
        halo = cut * cuts
        t_compute = seconds_per_particle_step(rows, n + halo) * (n + halo)
        bytes_step = halo * state_bytes
        ideal = t_one * (total / one) / gpus  # (weak: t_one; strong: t_one / gpus)
        row = {
            "dim": dim,
            "scaling": kind,
            "gpus": gpus,
            "particles": total,
            "particles_per_gpu": n,
            "halo_per_cut": cut,
            "halo_fraction": halo / n,
            "bytes_per_step_per_rank": 2 * bytes_step,  # sent and received
            "t_compute_ms": t_compute * 1e3,
            "t_ideal_ms": ideal * 1e3,
        }
        for name, (bandwidth, latency) in LINKS.items():
            messages = 2 * cuts + (0 if gpus == 1 else 2)  # halo send/recv + the reduction
            t_exchange = bytes_step / bandwidth + messages * latency
            row[f"t_exchange_ms [{name}]"] = t_exchange * 1e3
            row[f"efficiency [{name}]"] = ideal / (t_compute + t_exchange)
            row[f"comm_share [{name}]"] = t_exchange / (t_compute + t_exchange)
        overhead = host_overhead_seconds() if gpus > 1 else 0.0  # (1 GPU: the plain solver)
        staged = 2 * bytes_step / PCIE + bytes_step / LINKS["25 GB/s network"][0]
        t_written = t_compute + overhead + staged
        row["t_host_overhead_ms [as written, measured]"] = overhead * 1e3
        row["efficiency [as written: rows via the host]"] = ideal / t_written
        row["comm_share [as written: rows via the host]"] = (overhead + staged) / t_written
        out.append(row)
    return out


def main() -> None:
    rows = []
    for kind in ("weak", "strong"):
        rows += model(2, sys.argv[1], kind) + model(3, sys.argv[2], kind)
    for row in rows:
        print(json.dumps(row))
    if len(sys.argv) > 3:
        Path(sys.argv[3]).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
