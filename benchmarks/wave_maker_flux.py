"""The piston wave maker's energy flux along the flume, against linear theory.

    python3 benchmarks/wave_maker_flux.py DX OUT.h5 [KEY=VALUE ...]  # run and report
    python3 benchmarks/wave_maker_flux.py DX OUT.h5 --device cuda:0 [KEY=VALUE ...]
    python3 benchmarks/wave_maker_flux.py --report OUT.h5             # report an existing run

Runs ``wave_maker_2d`` as ``warpsph run`` builds it (the default preset first, then the
KEY=VALUE sets) with pressure and velocity probes at 11 levels (z = (j + 1/2) d/12, j = 0..10:
all below the troughs) in sections x = 0.1, 0.3, 0.6, 0.9, 1.2 m, and reports per section the
mean of sum_z p' u' dz over periods 4-7 (p', u' the deviations from their means: the wave's
energy flux through those levels, second order) against linear theory's
sum_z (1/2) rho g (H/2)^2 omega cosh^2(k z) / (sinh kd cosh kd) dz for Biesel's H. The time mean
of the evanescent modes' flux is zero, so the ratio is meaningful at the paddle too.
"""

import math
import sys
import warnings

import numpy as np
from warpsph.scenarios import wave_maker_2d as wm

from warpsph import PressureProbe, RunFile, VelocityProbe

SECTIONS = (0.1, 0.3, 0.6, 0.9, 1.2)
LEVELS = 11


def levels(depth: float) -> list:
    return [depth * (j + 0.5) / 12 for j in range(LEVELS)]


def simulate(dx: float, out: str, sets: list, device: str = "cpu") -> None:
    from warpsph.catalogue import build_scene
    from warpsph.runner import run

    warnings.simplefilter("ignore")
    scene = build_scene("wave_maker_2d", sets, dx=dx)
    depth = scene.fluids[0].shape.hi[1]
    for x in SECTIONS:
        for j, z in enumerate(levels(depth)):
            scene.add_probe(PressureProbe(f"p_{x:.1f}_{j}", (x, z)))
            scene.add_probe(VelocityProbe(f"u_{x:.1f}_{j}", (x, z)))
    run(scene, out, device=device, quiet=True)


def report(path: str) -> None:
    run = RunFile(path)
    scene = run.scene
    motion = scene.bodies[1].motion
    period = 1.0 / motion.frequency
    depth = scene.fluids[0].shape.hi[1]
    k = wm.wave_number(period, depth)
    height = wm.piston_height_ratio(k * depth) * 2.0 * abs(motion.amplitude[0])
    w = 2.0 * math.pi / period
    rho, g = scene.fluid.rest_density, 9.81
    dz = depth / 12
    scale = math.sinh(k * depth) * math.cosh(k * depth)
    amplitude = 0.5 * rho * g * (0.5 * height) ** 2 * w / scale
    theory = sum(amplitude * math.cosh(k * z) ** 2 * dz for z in levels(depth))
    print(f"linear theory through the probe levels: {theory:.4f} W/m")
    for x in SECTIONS:
        total = 0.0
        for j in range(LEVELS):
            p = run.series(f"p_{x:.1f}_{j}", "probes")
            u = run.series(f"u_{x:.1f}_{j}", "probes")
            m = (p.t >= 4 * period) & (p.t < 7 * period)
            dp = p[p.columns[1]][m] - p[p.columns[1]][m].mean()
            du = u["vx"][m] - u["vx"][m].mean()
            total += float(np.mean(dp * du)) * dz
        ratio = total / theory
        print(f"x = {x:.1f} m: mean flux {total:.4f} W/m, ratio to linear theory {ratio:.3f}")


if __name__ == "__main__":
    if sys.argv[1] == "--report":
        report(sys.argv[2])
    else:
        rest, device = sys.argv[3:], "cpu"
        if rest[:1] == ["--device"]:
            device, rest = rest[1], rest[2:]
        simulate(float(sys.argv[1]), sys.argv[2], rest, device)
        report(sys.argv[2])
