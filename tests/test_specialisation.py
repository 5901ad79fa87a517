"""Compile-time specialisation: what a scene does not use is neither compiled nor allocated.

Proof from Warp's generated C++ (the module source in the kernel cache) and from the arrays the
solver allocates, not from the feature flags themselves.
"""

from pathlib import Path

import warp as wp

from warpsph import ArtificialViscosity, Box, Fluid, Murnaghan, Scene, Tank
from warpsph.model import build_model
from warpsph.solver import Solver


def tank_scene(viscosity, q1, q2):
    scene = Scene(dim=2, dx=0.05, end_time=0.01, output_interval=0.01)
    water = Fluid(
        viscosity=viscosity,
        eos=Murnaghan(max_speed=3.0),
        artificial_viscosity=ArtificialViscosity(q1=q1, q2=q2),
    )
    scene.add_fluid(water, Box((0.0, 0.0), (0.5, 0.5)))
    scene.add_walls(Tank((0.0, 0.0), (0.5, 0.7)))
    return scene


def generated_source(kernel) -> str:
    module = kernel.module
    module.load("cpu")
    folder = Path(wp.config.kernel_cache_dir) / module.get_module_identifier()
    return "\n".join(p.read_text() for p in folder.glob("*.cpp"))


def prepared(scene):
    solver = Solver(build_model(scene), device="cpu")
    solver.prepare()
    return solver


def allocated(solver) -> set:
    """Names of the scratch arrays the solver allocated (fields of its specialised struct)."""
    return {
        name for name in solver.kernels.Scratch.vars if getattr(solver.scratch, name) is not None
    }


def test_inviscid_scene_compiles_and_allocates_no_viscosity():
    inviscid = prepared(tank_scene(viscosity=0.0, q1=0.0, q2=0.0))
    viscous = prepared(tank_scene(viscosity=1.0e-3, q1=0.05, q2=0.01))

    plain = generated_source(inviscid.kernels.interaction)
    full = generated_source(viscous.kernels.interaction)
    # member reads in the kernel body (struct definitions list every field, so look for reads)
    for member in ("(var_p).dynamic_viscosity", "(var_p).av_quadratic", "(var_p).av_linear"):
        assert member not in plain
        assert member in full
    assert "v_wall" not in plain and "v_wall" in full
    assert "v_wall" not in generated_source(inviscid.kernels.wall_state)
    assert "v_wall" in generated_source(viscous.kernels.wall_state)
    assert len(plain) < len(full)

    assert "v_wall" not in allocated(inviscid)
    assert "v_wall" in allocated(viscous)
    assert inviscid.kernels.interaction is not viscous.kernels.interaction


def test_scene_without_walls_compiles_no_wall_pass_and_no_motion():
    scene = Scene(dim=2, dx=0.05, end_time=0.01, output_interval=0.01, gravity=(0.0, 0.0))
    scene.add_fluid(Fluid(eos=Murnaghan(sound_speed=10.0)), Box((0.0, 0.0), (0.5, 0.5)))
    solver = prepared(scene)
    assert solver.kernels.wall_state is None
    names = allocated(solver)
    assert not {"body_velocity", "body_window", "force", "series_force"} & names
    source = generated_source(solver.kernels.advance)
    assert "body_window" not in source
    assert "(var_p).gravity" not in generated_source(solver.kernels.interaction)
