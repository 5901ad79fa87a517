"""PySPH's WCSPH on warpsph's `bench` 2D dam break (run inside the throwaway venv that
benchmarks/pysph_compare.sh makes; PySPH is not a dependency of warpsph).

Same geometry (a column a = 0.05715 m wide and 2a high in a 4a x 3a tank), spacing (from the
fluid particle count), kernel (Wendland C2: PySPH's WendlandQuintic), h = 1.3 dx, gamma = 7,
c0 = 20 sqrt(2 g a), three layers of boundary particles, a fixed step equal to warpsph's
initial one (C h / (c0 + 0)) so both codes take the same number of steps; outputs off. Prints
one JSON line: particles (fluid + boundary), steps, wall seconds of the solve (setup and
compilation excluded, as in warpsph bench), particle-steps/s.

    python pysph_dam_break.py --fluid 8000 --steps 200 [--openmp]
"""

import json
import math
import time

import numpy as np
from pysph.base.kernels import WendlandQuintic
from pysph.base.utils import get_particle_array
from pysph.solver.application import Application
from pysph.sph.scheme import WCSPHScheme

A = 0.05715
G = 9.81


class DamBreak(Application):
    def initialize(self):
        self.fluid_count = 8000
        self.steps = 200

    def add_user_options(self, group):
        group.add_argument("--fluid", type=int, default=8000)
        group.add_argument("--steps", type=int, default=200)

    def consume_user_options(self):
        self.fluid_count = self.options.fluid
        self.steps = self.options.steps
        self.dx = A * math.sqrt(2.0 / self.fluid_count)
        self.h = 1.3 * self.dx
        self.c0 = 20.0 * math.sqrt(2 * G * A)
        self.dt = 0.25 * self.h / self.c0
        self.scheme.configure(h0=self.h, hdx=1.3, c0=self.c0)

    def create_scheme(self):
        return WCSPHScheme(
            ["fluid"],
            ["boundary"],
            dim=2,
            rho0=1000.0,
            c0=1.0,
            h0=1.0,
            hdx=1.3,
            gy=-G,
            alpha=0.1,
            beta=0.0,
            gamma=7.0,
        )

    def configure_scheme(self):
        self.scheme.configure_solver(
            kernel=WendlandQuintic(dim=2),
            dt=self.dt,
            tf=self.dt * self.steps,
            adaptive_timestep=False,
            pfreq=10**9,
        )

    def create_particles(self):
        dx = self.dx
        nx, ny = int(round(A / dx)), int(round(2 * A / dx))
        xf, yf = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx)
        layers = 3
        lx, ly = int(round(4 * A / dx)), int(round(3 * A / dx))
        xs, ys = np.meshgrid(
            (np.arange(-layers, lx + layers) + 0.5) * dx, (np.arange(-layers, ly) + 0.5) * dx
        )
        inside = (xs > 0) & (xs < lx * dx) & (ys > 0)
        xs, ys = xs[~inside], ys[~inside]
        m = 1000.0 * dx * dx
        fluid = get_particle_array(
            name="fluid", x=xf.ravel(), y=yf.ravel(), m=m, h=self.h, rho=1000.0
        )
        boundary = get_particle_array(name="boundary", x=xs, y=ys, m=m, h=self.h, rho=1000.0)
        self.scheme.setup_properties([fluid, boundary])
        return [fluid, boundary]


if __name__ == "__main__":
    app = DamBreak()
    app.setup()  # particles, equations, code generation and compilation (cached after a run)
    start = time.perf_counter()
    app.solve()
    wall = time.perf_counter() - start
    particles = sum(pa.get_number_of_particles() for pa in app.particles)
    steps = app.solver.count
    print(
        json.dumps(
            {
                "code": "pysph",
                "fluid": app.fluid_count,
                "particles": particles,
                "steps": steps,
                "wall_s": wall,
                "particle_steps_per_s": particles * steps / wall,
            }
        )
    )
