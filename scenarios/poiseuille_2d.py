"""Verification: start-up plane Poiseuille flow (Morris, Fox & Zhu 1997), periodic 2D channel.

Channel L = 1 mm between no-slip walls, nu = 1e-6 m^2/s, driven from rest by a body force
F = 2e-4 m/s^2 (steady u_max = F L^2 / (8 nu) = 2.5e-5 m/s, Re = 0.0125). c0 = 10 u_max, no
artificial viscosity. Error: L_inf of the row-averaged profile over u_max at t = 0.0225, 0.045,
0.1125, 0.225 s and at steady state (1 s) against the series solution.
"""

from warpsph.scenarios import _channel as channel

FORCE = 2.0e-4  # F [m/s^2]
U_MAX = FORCE * channel.WIDTH**2 / (8.0 * channel.NU)
STUDY = {
    "dx": (channel.WIDTH / 10, channel.WIDTH / 20, channel.WIDTH / 40),
    "errors": ("linf_max", "linf_steady"),
}
"""Default ladder and error metrics of ``warpsph study poiseuille_2d``."""


def build(dx: float = channel.WIDTH / 20, end_time: float = 1.0):
    """The channel at rest, driven along x by the body force F from t = 0.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; L/10 to L/40 in the study
            (L = 1 mm).
        end_time [s]: simulated time. Allowed: > 0 (steady by 1 s).
    """
    return channel.channel(dx, end_time, FORCE, 0.0, U_MAX)


def exact(y, t):
    from warpsph.analysis import poiseuille_startup

    return poiseuille_startup(y, t, FORCE, channel.NU, channel.WIDTH)


METRICS = channel.METRICS
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """L_inf / u_max of the velocity profile at each reference time and at steady state."""
    return channel.report(path, exact, U_MAX, "start-up Poiseuille flow", figures)


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "poiseuille_2d", *__import__("sys").argv[1:]]))
