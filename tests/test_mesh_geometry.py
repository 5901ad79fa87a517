"""Triangle-mesh geometry (``Mesh``): a box-shaped mesh gives exactly the particles of Box,
SolidBox (hollow or not) and Tank; a sphere mesh fills the ball's volume; scenes with meshes
round-trip through the run file's JSON and refuse a changed file; bad input fails with one
line; a run with a mesh obstacle follows the built-in box's run bit for bit (the column
scenario's ``column_stl=builtin-stl`` too)."""

import hashlib
import math
import sys

import numpy as np
import pytest

from warpsph import Box, Fluid, RunFile, Scene, SceneError, SolidBox, Tank, geometry, solver
from warpsph.catalogue import build_scene, describe
from warpsph.cli import main
from warpsph.geometry import Mesh
from warpsph.runner import run

trimesh = pytest.importorskip("trimesh")

LO = (0.9, 0.25, 0.0)
EXTENT = (0.24, 0.16, 0.3)
LAYERS = 3


def box_file(folder, extent=EXTENT, name="box.stl", drop_face=False):
    """An STL box of ``extent`` [m] from the origin (binary STL: float32 vertices)."""
    mesh = trimesh.creation.box(extents=extent)
    mesh.apply_translation(-mesh.bounds[0])
    if drop_face:
        mesh.update_faces(np.arange(1, len(mesh.faces)))
    path = folder / name
    mesh.export(path)
    return path


def ascii_box_file(folder, extent=EXTENT, name="box_ascii.stl"):
    """The same box as ASCII STL (its decimals read back as the float64 of Box's corners)."""
    mesh = trimesh.creation.box(extents=extent)
    mesh.apply_translation(-mesh.bounds[0])
    path = folder / name
    path.write_text(mesh.export(file_type="stl_ascii"))
    return path


def hi_of(lo, extent):
    return tuple(a + b for a, b in zip(lo, extent))


@pytest.mark.parametrize("dx", [0.02, 0.013, 0.0171])  # whole dx, and not, on some axes
def test_box_mesh_gives_the_box_and_solid_box_particles(tmp_path, dx):
    path = ascii_box_file(tmp_path)
    hi = hi_of(LO, EXTENT)
    filled = Mesh(path, offset=LO)
    hollow = Mesh(path, offset=LO, hollow=True)
    assert filled.lo == LO and np.allclose(filled.hi, hi, rtol=0, atol=1e-15)
    assert np.array_equal(filled.points(dx, LAYERS), Box(LO, hi).points(dx, LAYERS))
    assert np.array_equal(
        filled.points(dx, LAYERS), SolidBox(LO, hi, hollow=False).points(dx, LAYERS)
    )
    shell = SolidBox(LO, hi, hollow=True).points(dx, LAYERS)
    assert np.array_equal(hollow.points(dx, LAYERS), shell)
    assert len(shell) < len(filled.points(dx, LAYERS))
    # binary STL (float32 corners, the lower ones 0: the same origin) and a mesh placed by
    # its corner: the same particles
    binary = Mesh.placed(box_file(tmp_path), LO, hollow=True)
    assert binary.lo == LO
    assert np.array_equal(binary.points(dx, LAYERS), shell)


@pytest.mark.parametrize("open_top", [True, False])
@pytest.mark.parametrize("dim", [2, 3])
def test_outside_of_a_box_mesh_is_the_tank(tmp_path, open_top, dim):
    dx = 0.02
    extent = (0.2, 0.1, 0.16)  # whole dx: Tank's inside as the mesh's
    path = ascii_box_file(tmp_path, extent)
    lo = (0.1, 0.0, 0.04) if dim == 3 else (0.1, 0.04)
    size = extent if dim == 3 else (extent[0], extent[2])
    container = Mesh(path, offset=lo, side="outside", open_top=open_top)
    walls = container.points(dx, LAYERS)
    tank = Tank(lo, hi_of(lo, size), open_top=open_top).points(dx, LAYERS)
    assert len(walls) > 0 and np.array_equal(walls, tank)
    if dim == 2:  # the section of a box is a rectangle: Box and SolidBox in 2D as well
        inside = Mesh(path, offset=lo, hollow=True).points(dx, LAYERS)
        assert np.array_equal(inside, SolidBox(lo, hi_of(lo, size)).points(dx, LAYERS))


def test_sphere_mesh_fills_the_ball(tmp_path):
    radius, dx = 0.5, 0.5 / 16
    ball = trimesh.creation.icosphere(subdivisions=3, radius=radius)
    path = tmp_path / "ball.stl"
    ball.export(path)
    centre = (1.0, 2.0, 0.5)
    mesh = Mesh(path, offset=centre)
    points = mesh.points(dx, LAYERS)
    r = np.linalg.norm(points - centre, axis=1)
    inradius = np.min(np.abs(np.einsum("fd,fd->f", ball.face_normals, ball.triangles[:, 0])))
    # every lattice point within the inscribed sphere is inside, none beyond the vertices'
    lattice = geometry.lattice(mesh.lo, mesh.hi, dx)
    rl = np.linalg.norm(lattice - centre, axis=1)
    assert np.all(r < radius) and np.count_nonzero(rl < inradius) == np.count_nonzero(r < inradius)
    # volume: the polyhedron's (trimesh) within 1 %, the ball's within 2 % (polyhedron -0.9 %)
    volume = len(points) * dx**3
    assert abs(volume / ball.volume - 1.0) < 0.01
    assert abs(volume / (4.0 / 3.0 * math.pi * radius**3) - 1.0) < 0.02
    # hollow: every point less than LAYERS dx below the surface (Euclidean) is kept, none
    # deeper than sqrt(3) LAYERS dx (the Chebyshev depth is >= the Euclidean / sqrt(3))
    shell = Mesh(path, offset=centre, hollow=True).points(dx, LAYERS)
    rs = np.linalg.norm(shell - centre, axis=1)
    assert np.count_nonzero(r > radius - LAYERS * dx) <= len(shell) < len(points)
    assert rs.min() > inradius - math.sqrt(3.0) * LAYERS * dx
    # 2D: the section by y = 0 (the middle) is a disc
    disc = Mesh(path, offset=(centre[0], centre[2])).points(dx, LAYERS)
    assert abs(len(disc) * dx**2 / (math.pi * radius**2) - 1.0) < 0.02
    assert np.all(np.linalg.norm(disc - (centre[0], centre[2]), axis=1) < radius)


def scene_with_meshes(fluid_path, wall_path):
    """A drop (fluid_path) in a 1 m container (wall_path, a 0.2 m cube, scaled by 5) beside a
    block (the cube)."""
    scene = Scene(dim=3, dx=0.05, end_time=0.01, output_interval=0.005, gravity=(0, 0, -9.81))
    scene.add_fluid(Fluid.water(max_speed=3.0), Mesh(fluid_path, offset=(0.3, 0.3, 0.3)))
    scene.add_walls(Mesh(wall_path, scale=5.0, side="outside", open_top=True), name="tank")
    scene.add_wall(Mesh(wall_path, offset=(0.6, 0.3, 0.0), hollow=True), name="block")
    return scene


def test_scene_json_round_trip_stores_absolute_path_and_hash(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ascii_box_file(tmp_path, (0.2, 0.2, 0.2), name="cube.stl")
    trimesh.creation.icosphere(subdivisions=2, radius=0.1).export(tmp_path / "drop.stl")
    scene = scene_with_meshes("drop.stl", "cube.stl").validate()
    shape = scene.bodies[1].shape
    assert shape.path == str(tmp_path / "cube.stl")  # made absolute
    assert shape.sha256 == hashlib.sha256((tmp_path / "cube.stl").read_bytes()).hexdigest()
    back = Scene.from_json(scene.to_json())
    assert back == scene and back.to_json() == scene.to_json()
    assert isinstance(back.fluids[0].shape, Mesh) and back.bodies[0].shape.side == "outside"
    back.validate()
    # a restart reads the scene back from the run file: a changed mesh file is refused
    (tmp_path / "cube.stl").write_text(
        trimesh.creation.box(extents=(0.3, 0.2, 0.2)).export(file_type="stl_ascii")
    )
    with pytest.raises(SceneError) as error:
        Scene.from_json(scene.to_json()).validate()
    text = str(error.value)
    assert "\n" not in text and text.startswith("bodies[0].shape.path=")
    assert "changed since" in text


def bad(shape, dim=3, fluid=False):
    scene = Scene(dim=dim, dx=0.05, gravity=(0.0,) * (dim - 1) + (-9.81,))
    block = Box((0.0,) * dim, (0.2,) * dim)
    scene.add_fluid(Fluid.water(max_speed=3.0), shape if fluid else block)
    if not fluid:
        scene.add_wall(shape, name="obstacle")
    with pytest.raises(SceneError) as error:
        scene.validate()
    text = str(error.value)
    assert "\n" not in text
    return text


def test_bad_input_fails_with_one_line(tmp_path, monkeypatch):
    path = ascii_box_file(tmp_path)
    holed = box_file(tmp_path, name="holed.stl", drop_face=True)
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(b"\x00\x01 not a mesh")
    where = "bodies[0].shape"
    assert bad(Mesh(tmp_path / "missing.stl")).startswith(f"{where}.path='{tmp_path}/missing")
    assert "an existing triangle-mesh file" in bad(Mesh(tmp_path / "missing.stl"))
    assert "closed (watertight) surface" in bad(Mesh(holed))
    assert "closed (watertight)" in bad(Mesh(holed, side="outside"))
    assert bad(Mesh(garbage)).startswith(f"{where}.path=")
    for scale in (0.0, -1.0, math.nan, math.inf, "1"):
        assert bad(Mesh(path, scale=scale)).startswith(f"{where}.scale={scale!r}: allowed")
    assert bad(Mesh(path, offset=(0.0, 0.0))).startswith(f"{where}.offset=(0.0, 0.0): allowed 3")
    assert bad(Mesh(path), dim=2).startswith(f"{where}.offset=(0.0, 0.0, 0.0): allowed 2")
    assert bad(Mesh(path, side="both")).startswith(f"{where}.side='both': allowed inside")
    assert bad(Mesh(path, side="outside", hollow=True)).startswith(f"{where}.hollow=True")
    assert bad(Mesh(path, open_top=True)).startswith(f"{where}.open_top=True")
    assert bad(Mesh(path, section=0.1)).startswith(f"{where}.section=0.1: allowed None in 3D")
    assert "a plane y through the mesh" in bad(Mesh(path, offset=(0, 0), section=1.0), dim=2)
    assert bad(Mesh(path, sha256="abc")).startswith(f"{where}.sha256='abc'")
    fluid = "fluids[0].shape"
    assert bad(Mesh(path, hollow=True), fluid=True).startswith(f"{fluid}.side=")
    assert bad(Mesh(path, side="outside"), fluid=True).startswith(f"{fluid}.side=")
    # without trimesh: one line naming the extra to install
    monkeypatch.setitem(sys.modules, "trimesh", None)
    monkeypatch.setattr(geometry, "_MESHES", {})
    text = bad(Mesh(path))
    assert text.startswith(f"{where}.path=") and 'pip install -e ".[mesh]"' in text


def test_column_scenario_takes_the_column_from_stl():
    assert "column_stl" in describe("column_impact_3d")
    built = build_scene("column_impact_3d", ["column_stl=builtin-stl"], dx=0.04)
    default = build_scene("column_impact_3d", [], dx=0.04)
    mesh, box = built.bodies[1].shape, default.bodies[1].shape
    assert isinstance(mesh, Mesh) and isinstance(box, SolidBox)
    layers = built.wall_layers
    assert np.array_equal(mesh.points(0.04, layers), box.points(0.04, layers))
    with pytest.raises(SceneError) as error:
        build_scene("column_impact_3d", ["column_stl=/no/such.stl"], dx=0.04)
    assert str(error.value).startswith("column_stl='/no/such.stl': allowed")


@pytest.fixture
def fixed_batches(monkeypatch):
    """Batches of steps set by the frame times alone, not by the wall clock: the split by
    ``solver.BATCH_SECONDS`` changes the trajectory in its last bits (measured: the column
    scenario at dx = 0.04 m, 0.5 s against 0.002 s batches, differs from t = 0.2 s on), so two
    runs on a loaded machine would not be comparable bit for bit."""
    monkeypatch.setattr(solver, "BATCH_SECONDS", 1.0e9)


def test_run_with_a_mesh_obstacle_is_the_run_with_the_box(tmp_path, fixed_batches):
    """A tiny 3D dam break onto a block: the block as an STL mesh gives the built-in
    SolidBox's run bit for bit (the same particles, in the same order)."""
    path = ascii_box_file(tmp_path, (0.1, 0.1, 0.2), name="block.stl")

    def scene(block):
        s = Scene(dim=3, dx=0.025, end_time=0.03, output_interval=0.015, gravity=(0, 0, -9.81))
        s.add_fluid(Fluid.water(max_speed=3.0), Box((0.0, 0.0, 0.0), (0.15, 0.2, 0.15)))
        s.add_walls(Tank((0.0, 0.0, 0.0), (0.4, 0.2, 0.2)), name="tank")
        s.add_wall(block, name="block", record_force=True)
        return s

    results = []
    for name, block in (
        ("box", SolidBox((0.25, 0.05, 0.0), (0.35, 0.15, 0.2))),
        ("mesh", Mesh(path, offset=(0.25, 0.05, 0.0), hollow=True)),
    ):
        run(scene(block), out=tmp_path / f"{name}.h5", quiet=True)
        results.append(RunFile(tmp_path / f"{name}.h5"))
    box, mesh = results
    assert mesh.summary["steps"] == box.summary["steps"] > 5
    assert np.array_equal(box.frame(-1)["x"], mesh.frame(-1)["x"])
    assert np.array_equal(box.series("block").data, mesh.series("block").data)


def test_column_force_from_stl_equals_the_built_in_column(tmp_path, fixed_batches):
    """The column scenario at dx = 0.05 m to t = 0.3 s (the front reaches the column at about
    0.25 s): the force series with ``column_stl=builtin-stl`` is the built-in one's bit for
    bit."""
    forces = []
    for tag, value in (("box", ""), ("stl", "builtin-stl")):
        argv = ["run", "column_impact_3d", "--dx", "0.05", "--t-end", "0.3", "--quiet"]
        argv += ["--no-report", "--set", f"column_stl={value}", "--out", str(tmp_path / tag)]
        assert main(argv) == 0
        forces.append(RunFile(tmp_path / tag / "column_impact_3d.h5").series("column").data)
    assert forces[0].shape == forces[1].shape and np.abs(forces[0][:, 1]).max() > 1.0
    assert np.array_equal(forces[0], forces[1])
