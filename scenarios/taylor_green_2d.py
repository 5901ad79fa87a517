"""Verification: 2D Taylor-Green vortex in a periodic unit box (exact decay, no walls).

u = -U e^{bt} cos(2 pi x) sin(2 pi y), v = U e^{bt} sin(2 pi x) cos(2 pi y), b = -8 pi^2 / Re,
so |u|max = U e^{bt} and KE/KE0 = e^{2bt}. U = 1 m/s, L = 1 m, rho0 = 1 kg/m^3 (nondimensional
units), nu = U L / Re. The initial pressure is the exact one (an optional background pressure
p_b can keep it positive: no free surface). Errors: the decay rate of |u|max (least-squares slope of
log |u|max over the run) and KE(t_end)/KE0, each relative to the exact value. At Re = 1000 the
artificial viscosity's damping dominates the physical one: run with ``--set q2=0.02`` to see it.
"""

import math
from pathlib import Path

import numpy as np

from warpsph import ArtificialViscosity, Box, Fluid, Murnaghan, Scene, TaylorGreen
from warpsph.metrics import Metric

STUDY = {
    "dx": (1 / 25, 1 / 50, 1 / 75, 1 / 100),
    "errors": ("decay_rate_rel_error", "kinetic_energy_rel_error"),
}
"""Default ladder and error metrics of ``warpsph study taylor_green_2d``."""


def build(
    dx: float = 1 / 50,
    reynolds: float = 100.0,
    end_time: float = 1.0,
    sound_speed: float = 10.0,
    background_pressure: float = 0.0,
    q1: float = 0.0,
    q2: float = 0.0,
) -> Scene:
    """c0 = 10 U. ``background_pressure`` p_b [Pa] (default 0): a p_b large enough to keep the
    pressure positive (> rho0 U^2 / 2) suppresses the tensile instability but adds the error
    p_b grad(1/rho) of the symmetric pressure gradient; at this c0 that error wins.

    Args:
        dx [m]: particle spacing (the box is 1 m). Allowed: a number in [1e-6, 10]; 1/25 to 1/100.
        reynolds: Reynolds number U L / nu (U = L = 1). Allowed: > 0.
        end_time [s]: simulated time. Allowed: > 0.
        sound_speed [m/s]: speed of sound c0. Allowed: a number in (0, 1e5].
        background_pressure [Pa]: background pressure p_b added to every pressure. Allowed: >= 0.
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
    """
    from warpsph.scene import require

    require(reynolds > 0, "reynolds", reynolds, "a number > 0")
    fluid = Fluid(
        rest_density=1.0,
        viscosity=1.0 / reynolds,  # mu = rho0 U L / Re
        eos=Murnaghan(gamma=7.0, sound_speed=sound_speed, background_pressure=background_pressure),
        artificial_viscosity=ArtificialViscosity(q1=q1, q2=q2),
    )
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=end_time / 20,
        gravity=(0.0, 0.0),
        periodic=(True, True),
        domain=((0.0, 0.0), (1.0, 1.0)),
        hydrostatic_init=False,
    )
    scene.add_fluid(fluid, Box((0.0, 0.0), (1.0, 1.0)), velocity=TaylorGreen(1.0, 1.0))
    return scene


def decay(path):
    """(t [s], |u|max [m/s], KE [J per unit depth]) of every frame, and the scene."""
    from warpsph import FLUID, RunFile

    run = RunFile(path)
    scene = run.scene
    mass = scene.fluid.rest_density * scene.dx**2
    rows = []
    for frame in run.frames():
        data = frame.fields("v", "body")
        v = data["v"][data["body"] == FLUID].astype(np.float64)
        speed2 = np.sum(v * v, axis=1)
        rows.append((frame.time, math.sqrt(speed2.max()), 0.5 * mass * speed2.sum()))
    return np.array(rows).T, scene


METRICS = {
    "decay_rate_rel_error": Metric(
        "decay rate of |u|max", "rel", "exact {decay_rate_exact:.4g} 1/s", 0.05, "validation README"
    ),
    "kinetic_energy_rel_error": Metric(
        "KE(t_end) / KE0", "rel", "exact {kinetic_energy_ratio_exact:.4g}"
    ),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """Decay rate of |u|max and KE(t_end)/KE0 against the exact solution; ``figures``: a plot of
    both against time beside the run file."""
    (t, umax, ke), scene = decay(path)
    reynolds = scene.fluid.rest_density / scene.fluid.viscosity  # U = L = 1
    exact_rate = -8.0 * math.pi**2 / reynolds
    rate = float(np.polyfit(t, np.log(umax), 1)[0])
    ke_ratio = float(ke[-1] / ke[0])
    exact_ke = math.exp(2.0 * exact_rate * t[-1])
    out = {
        "reynolds": reynolds,
        "decay_rate": rate,
        "decay_rate_exact": exact_rate,
        "decay_rate_rel_error": abs(rate / exact_rate - 1.0),
        "kinetic_energy_ratio": ke_ratio,
        "kinetic_energy_ratio_exact": exact_ke,
        "kinetic_energy_rel_error": abs(ke_ratio / exact_ke - 1.0),
    }
    if figures:
        from warpsph.post import plot_lines

        path = Path(path)
        plot_lines(
            path.with_name(f"{path.stem}_decay.png"),
            f"Taylor-Green vortex, Re = {reynolds:g}, dx = {scene.dx:.4g}",
            [
                ("|u|max, warpsph", t, umax, "o"),
                ("|u|max, exact", t, np.exp(exact_rate * t), "-"),
                ("KE/KE0, warpsph", t, ke / ke[0], "s"),
                ("KE/KE0, exact", t, np.exp(2 * exact_rate * t), "--"),
            ],
            "t [s]",
            "decay",
        )
    return out


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "taylor_green_2d", *__import__("sys").argv[1:]]))
