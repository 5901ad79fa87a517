"""Seed case A: 2D dam break over a wet bottom (Janosi et al. 2004, SPHERIC test 5).

Reservoir 0.38 m long, h0 = 0.15 m deep, behind a thin gate at x = 0.38 m that is pulled up at
1.5 m/s (SPHysics test 2, Crespo et al. 2008); downstream a wet bed of depth ``bed_depth``
(0.018 m, or 0.038 m for the digitised outlines). The flume is cut at 2 m, far enough that the
bore does not reach the end before 0.6 s. The gate plate is ceil(2h/dx) particles thick and
starts at x = 0.38 m; the bed starts behind it.
"""

from warpsph import ArtificialViscosity, Box, Fluid, Murnaghan, Plate, Scene, Tank, Translate

RESERVOIR_LENGTH = 0.38
RESERVOIR_DEPTH = 0.15
FLUME_LENGTH = 2.0
TANK_HEIGHT = 0.3


def build(
    dx: float = 0.005,
    bed_depth: float = 0.018,
    gate_speed: float = 1.5,
    end_time: float = 0.6,
    q1: float = 0.05,
    q2: float = 0.0,
) -> Scene:
    g = 9.81
    water = Fluid(
        rest_density=1000.0,
        viscosity=1.0e-3,
        eos=Murnaghan(gamma=7.0, max_speed=2.5 * (g * RESERVOIR_DEPTH) ** 0.5),
        artificial_viscosity=ArtificialViscosity(q1=q1, q2=q2),
    )
    scene = Scene(dim=2, dx=dx, end_time=end_time, output_interval=0.01, gravity=(0.0, -g))
    layers = scene.wall_layers
    gate_end = RESERVOIR_LENGTH + layers * dx
    scene.add_fluid(water, Box((0.0, 0.0), (RESERVOIR_LENGTH, RESERVOIR_DEPTH)))
    scene.add_fluid(water, Box((gate_end, 0.0), (FLUME_LENGTH, bed_depth)))
    scene.add_walls(Tank((0.0, 0.0), (FLUME_LENGTH, TANK_HEIGHT)), name="flume")
    scene.add_wall(
        Plate(x=RESERVOIR_LENGTH, bottom=0.0, top=RESERVOIR_DEPTH + 0.01),
        name="gate",
        motion=Translate((0.0, gate_speed)),
    )
    rise = gate_speed * end_time
    margin = 2 * layers * dx
    scene.domain = (
        (-margin, -margin),
        (FLUME_LENGTH + margin, max(TANK_HEIGHT, RESERVOIR_DEPTH + 0.01 + rise) + margin),
    )
    return scene


if __name__ == "__main__":
    from warpsph.cli import main

    raise SystemExit(main(["run", "dam_break_wet_2d", *__import__("sys").argv[1:]]))
