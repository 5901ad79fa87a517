"""Density: Shepard filter vs plain summation on a uniform lattice with a free surface."""

import numpy as np
import pytest
from helpers import evaluate

from warpsph import ArtificialViscosity, Box, Fluid, Murnaghan, Scene


def block_scene(dim, density, kernel="wendland_c2"):
    scene = Scene(
        dim=dim,
        dx=0.1,
        end_time=1.0,
        output_interval=1.0,
        gravity=(0.0,) * dim,
        kernel=kernel,
        density=density,
    )
    water = Fluid(
        eos=Murnaghan(sound_speed=10.0), artificial_viscosity=ArtificialViscosity(q1=0.0, q2=0.0)
    )
    scene.add_fluid(water, Box((0.0,) * dim, (1.0,) * dim))
    return scene


def interior_and_surface(fields, dx, width):
    x = fields["x"]
    depth = np.minimum(x, width - x).min(axis=1)
    return depth > 3 * dx, depth < dx  # beyond the support / the outermost layer


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ["wendland_c2", "cubic_spline"])
def test_shepard_returns_rest_density_everywhere(dim, kernel, device):
    solver = evaluate(block_scene(dim, "shepard", kernel), device)
    rho = solver.fields()["rho"]
    assert np.allclose(rho, 1000.0, rtol=1e-5)  # interior and free surface alike


@pytest.mark.parametrize("dim", [2, 3])
def test_plain_summation_is_deficient_at_the_free_surface(dim, device):
    scene = block_scene(dim, "summation")
    fields = evaluate(scene, device).fields()
    interior, surface = interior_and_surface(fields, scene.dx, 1.0)
    rho = fields["rho"]
    # interior: the lattice sum of W (within 1.1 % of rho0 at h = 1.3 dx, see test_kernels)
    assert np.allclose(rho[interior], rho[interior].mean(), rtol=1e-5)
    assert abs(rho[interior].mean() / 1000.0 - 1.0) < 0.015
    # outermost layer: roughly half the support is empty
    assert rho[surface].max() < 0.8 * 1000.0


def test_continuity_mode_starts_with_a_shepard_reinitialisation(device):
    solver = evaluate(block_scene(2, "continuity"), device)
    assert np.allclose(solver.fields()["rho"], 1000.0, rtol=1e-5)
