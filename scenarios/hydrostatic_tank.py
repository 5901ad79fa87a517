"""Hydrostatic tank: water at rest in an open tank, 2D or 3D.

Reference: p = rho0 g (H - z) (hydrostatics); the test compares bin-averaged fluid and wall
pressure after the start-up transient has decayed.
"""

from warpsph import (
    Box,
    Fluid,
    PressureProbe,
    Scene,
    Tank,
    VelocityProbe,
    WaveGauge,
)
from warpsph.metrics import Metric


def build(
    dim: int = 2,
    dx: float = 0.02,
    depth: float = 0.5,
    width: float = 0.5,
    end_time: float = 1.0,
    q2: float = 0.1,
) -> Scene:
    """A ``width`` wide (square in 3D) tank filled to ``depth`` [m]; c0 = 10 sqrt(2 g depth).

    The force on the tank is recorded: in the mean it carries the weight of the water. Probes on
    the centre line: pressure at a quarter and at half the depth and (dry) above the water, the
    velocity at half depth, and a wave gauge reading the water level.

    Args:
        dim: number of space dimensions. Allowed: 2 or 3.
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10].
        depth [m]: water depth H (c0 = 10 sqrt(2 g H)). Allowed: > 0.
        width [m]: inside width of the tank (square in 3D). Allowed: > 0.
        end_time [s]: simulated time (the report averages its second half). Allowed: > 0.
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
    """
    g = 9.81
    gravity = (0.0, -g) if dim == 2 else (0.0, 0.0, -g)
    lo = (0.0,) * dim
    water = Fluid.water(max_speed=(2.0 * g * depth) ** 0.5, viscosity=0.0, q2=q2)
    scene = Scene(dim=dim, dx=dx, end_time=end_time, output_interval=end_time / 10, gravity=gravity)
    fluid_hi = (width,) * (dim - 1) + (depth,)
    tank_hi = (width,) * (dim - 1) + (1.25 * depth,)
    scene.add_fluid(water, Box(lo, fluid_hi))
    scene.add_wall(Tank(lo, tank_hi, open_top=True), name="tank", record_force=True)
    centre = (0.5 * width,) * (dim - 1)
    scene.add_probe(PressureProbe("p_quarter", (*centre, 0.25 * depth)))
    scene.add_probe(PressureProbe("p_half", (*centre, 0.5 * depth)))
    scene.add_probe(PressureProbe("p_dry", (*centre, 1.2 * depth)))
    scene.add_probe(VelocityProbe("v_half", (*centre, 0.5 * depth)))
    scene.add_probe(WaveGauge("level", centre, bottom=0.0, top=1.2 * depth))
    return scene


STUDY = {
    "dx": (0.05, 0.025, 0.0125),
    "errors": ("pressure_max_rel_error", "wall_pressure_rel_error", "kinetic_energy_ratio"),
}
"""Default ladder and error metrics of ``warpsph study hydrostatic_tank`` (2D; 3D: --set dim=3)."""


METRICS = {
    "pressure_max_rel_error": Metric(
        "fluid pressure, worst of 8 depth bins",
        "rel",
        "rho0 g (H - z), mean over the second half",
        0.02,
        "validation README",
    ),
    "wall_pressure_rel_error": Metric(
        "bottom wall pressure", "rel", "rho0 g H", 0.02, "validation README"
    ),
    "kinetic_energy_ratio": Metric(
        "kinetic energy at the end", "", "the column's potential energy M g H / 2"
    ),
    "lost": Metric("particles through a wall or out", "", "none", 0, "validation README"),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """Pressure against rho0 g (H - z), time-averaged over the second half of the run (worst of
    eight bins over the lower 80 % of the depth, and the bottom wall's first layer), and the
    residual kinetic energy at the end over the potential energy M g H / 2 of the column.
    ``figures``: also a plot of the time-averaged profile against the exact one."""
    import numpy as np

    from warpsph import FLUID, LOST, RunFile
    from warpsph.analysis import hydrostatic_errors

    run = RunFile(path)
    scene = run.scene
    first = run.frame(0).fields("x", "body")
    z0 = first["x"][first["body"] == FLUID, -1]
    surface = float(z0.max() + 0.5 * scene.dx)
    last = run.frame(-1)
    data = last.fields("v", "body")
    v = data["v"][data["body"] == FLUID].astype(np.float64)
    lost = int(np.count_nonzero(data["body"] == LOST))
    end_time = last.time
    g = float(np.linalg.norm(scene.gravity))
    rho0 = scene.fluid.rest_density
    fluid_err, wall_err, centres = hydrostatic_errors(path, surface, 0.5 * end_time, rho0, g)
    kinetic = 0.5 * float(np.sum(v * v))  # per unit particle mass
    potential = 0.5 * g * surface * len(v)
    out = {
        "surface_m": surface,
        "pressure_rel_error": [float(e) for e in fluid_err],
        "pressure_max_rel_error": float(np.abs(fluid_err).max()),
        "wall_pressure_rel_error": abs(float(wall_err)),
        "kinetic_energy_ratio": kinetic / potential,
        "lost": lost,
    }
    if figures:
        from pathlib import Path

        from warpsph.post import plot_lines

        path = Path(path)
        exact = rho0 * g * (surface - centres)
        plot_lines(
            path.with_name(f"{path.stem}_pressure.png"),
            f"hydrostatic pressure (mean over t >= {0.5 * end_time:g} s)",
            [
                ("warpsph (bin means)", exact * (1.0 + fluid_err), centres, "o"),
                ("rho0 g (H - z)", exact, centres, "-"),
            ],
            "p [Pa]",
            "z [m]",
        )
    return out


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "hydrostatic_tank", *__import__("sys").argv[1:]]))
