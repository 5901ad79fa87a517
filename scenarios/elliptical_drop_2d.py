"""Verification: Monaghan's (1994) elliptical drop, a free surface without walls (2D).

A circular drop of radius R = 1 m (rho0 = 1000 kg/m^3, no gravity, inviscid) starts with the
velocity u = -A0 x, v = A0 y, A0 = 100 1/s, and its exact pressure p = rho0 A0^2 (R^2 - r^2) / 2;
it stays an ellipse whose semi-axes follow the ODE dA/dt = A^2 (a^4 - 1)/(a^4 + 1), da/dt = -A a,
b = 1/a (area conserved). c0 = 1400 m/s (Monaghan). Errors: the semi-axes a (x, shrinking) and
b (y) at t = 0.0076 s (R times the largest |x|, |y| of the fluid over their initial values)
against the exact a = 0.5143 m, b = 1.9445 m.
"""

from pathlib import Path

import numpy as np

from warpsph import Fluid, Scene, Sphere, StagnationFlow
from warpsph.metrics import Metric

RADIUS = 1.0
RATE = 100.0  # A0 [1/s]
DATA = ("analytic", "elliptical_drop_monaghan1994_exact.csv")
STUDY = {
    "dx": (0.05, 0.025, 0.0125),
    "errors": ("a_rel_error", "b_rel_error"),
}
"""Default ladder and error metrics of ``warpsph study elliptical_drop_2d``."""


def build(
    dx: float = 0.025,
    end_time: float = 0.0076,
    sound_speed: float = 1400.0,
    q1: float = 0.0,
    q2: float = 0.1,
) -> Scene:
    """Q2 = 0.1 (Monaghan's alpha = 0.1, linear), no physical viscosity.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; 0.0125 to 0.05 in the study
            ladder.
        end_time [s]: simulated time; the errors are taken there. Allowed: > 0
            (0.0076 s: a = 0.514 m).
        sound_speed [m/s]: speed of sound c0. Allowed: a number in (0, 1e5].
        q1: quadratic artificial viscosity Q1 (Monaghan's beta). Allowed: a number in [0, 10].
        q2: linear artificial viscosity Q2 (Monaghan's alpha). Allowed: a number in [0, 10].
    """
    fluid = Fluid.water(sound_speed=sound_speed, viscosity=0.0, q1=q1, q2=q2)
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=end_time / 19,
        gravity=(0.0, 0.0),
        hydrostatic_init=False,
        domain=((-1.5, -2.5), (1.5, 2.5)),
    )
    scene.add_fluid(
        fluid, Sphere((0.0, 0.0), RADIUS), velocity=StagnationFlow(RATE, (0.0, 0.0), RADIUS)
    )
    return scene


def semi_axes(path):
    """(t [s], a [m], b [m]) of every frame: R times the largest |x| and |y| of the fluid over
    their values at t = 0 (exact for the affine motion of an ellipse: the outermost lattice
    rows map onto themselves, so no surface offset needs guessing)."""
    from warpsph import FLUID, RunFile

    rows = []
    for frame in RunFile(path).frames():
        data = frame.fields("x", "body")
        x = data["x"][data["body"] == FLUID]
        rows.append((frame.time, *np.abs(x).max(axis=0)))
    t, a, b = np.array(rows).T
    return t, RADIUS * a / a[0], RADIUS * b / b[0]


METRICS = {
    "a_rel_error": Metric(
        "semi-axis a at the end", "rel", "Monaghan's ODE {a_exact:.4g} m", 0.02, "validation README"
    ),
    "b_rel_error": Metric(
        "semi-axis b at the end", "rel", "Monaghan's ODE {b_exact:.4g} m", 0.02, "validation README"
    ),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """Semi-axes at the end time against the exact ODE solution (interpolated in t)."""
    from warpsph.analysis import read_reference, reference_file

    t, a, b = semi_axes(path)
    exact = read_reference(reference_file(*DATA))
    a_exact = float(np.interp(t[-1], exact["t_s"], exact["a_m"]))
    b_exact = float(np.interp(t[-1], exact["t_s"], exact["b_m"]))
    out = {
        "t": float(t[-1]),
        "a": float(a[-1]),
        "a_exact": a_exact,
        "a_rel_error": abs(a[-1] / a_exact - 1.0),
        "b": float(b[-1]),
        "b_exact": b_exact,
        "b_rel_error": abs(b[-1] / b_exact - 1.0),
    }
    if figures:
        from warpsph.post import plot_lines

        path = Path(path)
        plot_lines(
            path.with_name(f"{path.stem}_semi_axes.png"),
            "elliptical drop",
            [
                ("a, warpsph", t, a, "o"),
                ("b, warpsph", t, b, "s"),
                ("a, exact", exact["t_s"], exact["a_m"], "-"),
                ("b, exact", exact["t_s"], exact["b_m"], "--"),
            ],
            "t [s]",
            "semi-axis [m]",
        )
    return out


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "elliptical_drop_2d", *__import__("sys").argv[1:]]))
