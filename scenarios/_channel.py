"""Shared by poiseuille_2d and couette_2d: a periodic 2D channel between two walls (Morris, Fox &
Zhu 1997: L = 1 mm, nu = 1e-6 m^2/s, rho0 = 1000 kg/m^3) and its start-up comparison."""

from pathlib import Path

import numpy as np

from warpsph import ArtificialViscosity, Box, Fluid, Murnaghan, Scene, SolidBox, Translate
from warpsph.metrics import Metric

WIDTH = 1.0e-3  # L [m]
NU = 1.0e-6  # [m^2/s]
RHO = 1000.0
TIMES = (0.0225, 0.045, 0.1125, 0.225, 1.0)
"""Profile times [s] of the reference files (L^2/nu = 1 s: steady by t = 1 s)."""


def channel(dx: float, end_time: float, body_force: float, plate_speed: float, max_speed):
    """The channel, one wall-layer stack below y = 0 and above y = L, periodic along x (length
    L); the upper wall slides at ``plate_speed`` [m/s]; ``body_force`` [m/s^2] along x."""
    fluid = Fluid(
        rest_density=RHO,
        viscosity=NU * RHO,
        eos=Murnaghan(gamma=7.0, max_speed=max_speed),
        artificial_viscosity=ArtificialViscosity(q1=0.0, q2=0.0),
    )
    scene = Scene(
        dim=2,
        dx=dx,
        end_time=end_time,
        output_interval=end_time / 20,
        gravity=(body_force, 0.0),
        periodic=(True, False),
        hydrostatic_init=False,
        snapshot_times=tuple(t for t in TIMES if t <= end_time),
    )
    depth = scene.wall_layers * dx
    scene.domain = ((0.0, -depth), (WIDTH, WIDTH + depth))
    scene.add_fluid(fluid, Box((0.0, 0.0), (WIDTH, WIDTH)))
    scene.add_wall(SolidBox((0.0, -depth), (WIDTH, 0.0), hollow=False), name="lower")
    motion = Translate((plate_speed, 0.0)) if plate_speed else None
    scene.add_wall(
        SolidBox((0.0, WIDTH), (WIDTH, WIDTH + depth), hollow=False), name="upper", motion=motion
    )
    return scene


METRICS = {
    "linf_max": Metric(
        "L-inf error / u_max, worst frame", "rel", "the series solution", 0.03, "validation README"
    ),
    "linf_steady": Metric("L-inf error / u_max, last frame", "rel", "the series solution"),
}
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, exact, speed_scale: float, title: str, figures: bool) -> dict:
    """L_inf error of the row-averaged profile over ``speed_scale`` at each reference time
    and at the last frame (steady); ``exact(y, t)`` the series solution."""
    from warpsph import RunFile
    from warpsph.analysis import channel_profile

    out = {"t": [], "linf_rel": []}
    lines = []
    run = RunFile(path)
    scene, last = run.scene, run.times.max()
    for t in [t for t in TIMES if t <= last + 1e-9]:
        frame = run.frame_at(t)
        data = frame.fields("x", "v", "body")
        y, u = channel_profile(data["x"], data["v"], data["body"], scene.dx)
        reference = exact(y, frame.time)
        out["t"].append(frame.time)
        out["linf_rel"].append(float(np.abs(u - reference).max() / speed_scale))
        lines.append((f"t = {t:g} s, warpsph", u, y, "o"))
        fine = np.linspace(0.0, WIDTH, 101)
        lines.append((f"t = {t:g} s, exact", exact(fine, t), fine, "-"))
    out["linf_max"] = max(out["linf_rel"])
    out["linf_steady"] = out["linf_rel"][-1]
    if figures:
        from warpsph.post import plot_lines

        path = Path(path)
        plot_lines(path.with_name(f"{path.stem}_profiles.png"), title, lines, "u [m/s]", "y [m]")
    return out
