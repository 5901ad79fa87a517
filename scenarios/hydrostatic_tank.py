"""Hydrostatic tank: water at rest in an open tank, 2D or 3D.

Reference: p = rho0 g (H - z) (hydrostatics); the test compares bin-averaged fluid and wall
pressure after the start-up transient has decayed.
"""

from warpsph import (
    ArtificialViscosity,
    Box,
    Fluid,
    Murnaghan,
    PressureProbe,
    Scene,
    Tank,
    VelocityProbe,
    WaveGauge,
)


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
    """
    g = 9.81
    gravity = (0.0, -g) if dim == 2 else (0.0, 0.0, -g)
    lo = (0.0,) * dim
    water = Fluid(
        rest_density=1000.0,
        viscosity=0.0,
        eos=Murnaghan(gamma=7.0, max_speed=(2.0 * g * depth) ** 0.5),
        artificial_viscosity=ArtificialViscosity(q1=0.05, q2=q2),
    )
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


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "hydrostatic_tank", *__import__("sys").argv[1:]]))
