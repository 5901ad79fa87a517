"""Verification: start-up Couette flow (Morris, Fox & Zhu 1997), periodic 2D channel.

Channel L = 1 mm, nu = 1e-6 m^2/s, fluid at rest, lower wall fixed, upper wall sliding at
v0 = 1.25e-5 m/s from t = 0 (Re = 0.0125). c0 = 10 v0, no artificial viscosity. Error: L_inf of
the row-averaged profile over v0 at t = 0.0225, 0.045, 0.1125, 0.225 s and at steady state (1 s)
against the series solution.
"""

from warpsph.scenarios import _channel as channel

PLATE_SPEED = 1.25e-5  # v0 [m/s]
STUDY = {
    "dx": (channel.WIDTH / 10, channel.WIDTH / 20, channel.WIDTH / 40),
    "errors": ("linf_max", "linf_steady"),
}
"""Default ladder and error metrics of ``warpsph study couette_2d``."""


def build(dx: float = channel.WIDTH / 20, end_time: float = 1.0):
    """The channel at rest, its upper wall sliding at v0 from t = 0.

    Args:
        dx [m]: particle spacing. Allowed: a number in [1e-6, 10]; L/10 to L/40 in the study
            (L = 1 mm).
        end_time [s]: simulated time. Allowed: > 0 (steady by 1 s).
    """
    return channel.channel(dx, end_time, 0.0, PLATE_SPEED, PLATE_SPEED)


def exact(y, t):
    from warpsph.analysis import couette_startup

    return couette_startup(y, t, PLATE_SPEED, channel.NU, channel.WIDTH)


METRICS = channel.METRICS
"""What the report's figures are judged against (``warpsph.metrics``)."""


def report(path, figures: bool = True) -> dict:
    """L_inf / v0 of the velocity profile at each reference time and at steady state."""
    return channel.report(path, exact, PLATE_SPEED, "start-up Couette flow", figures)


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "couette_2d", *__import__("sys").argv[1:]]))
