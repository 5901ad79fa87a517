"""Hydrostatic tank: p = rho0 g (H - z) in the fluid and on the wall; nothing leaks; mass kept.

The start from the hydrostatic density leaves a weakly damped acoustic sloshing of a few per cent,
so pressures are averaged over the frames of the second half of the run (t >= 0.5 end_time):
one second of simulated time is ~15 periods of the vertical acoustic mode (4 H / c0).
Tolerance: 2 % of the local hydrostatic pressure in every 10 %-deep bin of the lower 80 %.
"""

import numpy as np
import pytest

from warpsph.cli import build_scene
from warpsph.model import build_model
from warpsph.run import run

G, RHO0 = 9.81, 1000.0


def averaged_profile(path, depth, dim, first_time):
    import h5py

    with h5py.File(path) as f:
        frames = [f["frames"][k] for k in sorted(f["frames"])]
        frames = [g for g in frames if g.attrs["time"] >= first_time]
        edges = np.linspace(0.0, 0.8 * depth, 9)
        fluid_err, wall_err = [], []
        for g in frames:
            x, p, body = g["x"][:], g["p"][:], g["body"][:]
            z = x[:, -1]
            fluid = body == -1
            row = []
            for lo, hi in zip(edges[:-1], edges[1:]):
                m = fluid & (z >= lo) & (z < hi)
                row.append((p[m].mean(), RHO0 * G * (depth - z[m].mean())))
            fluid_err.append(row)
            # first bottom wall layer away from the corners: its extrapolated pressure
            inner = np.all((x[:, :-1] > 0.2 * depth) & (x[:, :-1] < 0.4 * depth), axis=1)
            m = (body == 0) & inner & (z < 0) & (z > -scene_dx(path))
            wall_err.append((p[m].mean(), RHO0 * G * (depth - z[m].mean())))
        fluid = np.array(fluid_err).mean(axis=0)
        wall = np.array(wall_err).mean(axis=0)
        last = {name: frames[-1][name][:] for name in ("x", "v", "body")}
        return fluid[:, 0] / fluid[:, 1] - 1.0, wall[0] / wall[1] - 1.0, last


def scene_dx(path):
    import json

    import h5py

    with h5py.File(path) as f:
        return json.loads(f.attrs["scene"])["dx"]


def check_tank(tmp_path, dim, dx, depth, width, end_time, ratio, tolerance, device):
    scene = build_scene(
        "hydrostatic_tank",
        [
            f"dim={dim}",
            f"depth={depth}",
            f"width={width}",
            f"end_time={end_time}",
            f"smoothing_ratio={ratio}",
            f"output_interval={end_time / 40}",
        ],
        dx=dx,
    )
    model = build_model(scene)
    # the lattice fills whole rows: the free surface is at the top row + dx/2
    surface = model.positions[model.bodies == -1, -1].max() + 0.5 * dx
    out = tmp_path / "tank.h5"
    result = run(scene, out=out, device=device, quiet=True)
    fluid_err, wall_err, last = averaged_profile(out, surface, dim, 0.5 * end_time)
    assert np.abs(fluid_err).max() < tolerance, fluid_err
    assert abs(wall_err) < tolerance, wall_err
    # nothing crosses a wall, nothing is lost, mass (particle count x constant mass) is kept
    x, body = last["x"], last["body"]
    fluid = body == -1
    assert result.lost == 0
    assert np.count_nonzero(fluid) == model.fluid_count
    assert np.all(x[fluid] > 0.0) and np.all(x[fluid, :-1] < width)
    # at rest: the residual speed is a small fraction of the free-fall speed sqrt(2 g H)
    assert np.linalg.norm(last["v"][fluid], axis=1).max() < 0.05 * np.sqrt(2 * G * depth)
    return out, model


def test_hydrostatic_tank_2d(tmp_path, device):
    out, model = check_tank(tmp_path, 2, 0.02, 0.5, 0.5, 1.0, 1.5, 0.02, device)
    # the force on the tank carries the weight of the water (per unit depth in 2D)
    import h5py

    with h5py.File(out) as f:
        series = f["series/force/tank"][:]
    later = series[:, 0] >= 0.5
    weight = model.fluid_count * model.constants["particle_mass"] * G
    assert abs(series[later, 2].mean() / -weight - 1.0) < 0.01
    assert abs(series[later, 1].mean()) < 0.01 * weight
    assert np.all(np.diff(series[:, 0]) > 0)  # one row per step, in time order


def test_hydrostatic_tank_2d_default_smoothing_ratio(tmp_path, device):
    """At h = 1.3 dx the lattice gradient moment is 0.974 (test_kernels), so the equilibrium
    pressure sits ~3 % high at this resolution: documented in docs/accuracy.md."""
    check_tank(tmp_path, 2, 0.02, 0.5, 0.5, 1.0, 1.3, 0.04, device)


@pytest.mark.parametrize("dx", [0.025])
def test_hydrostatic_tank_3d(tmp_path, dx, device):
    check_tank(tmp_path, 3, dx, 0.5, 0.15, 0.6, 1.5, 0.02, device)
