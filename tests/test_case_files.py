"""Case files (TOML): the scene JSON's schema, runnable with `warpsph run case.toml`, and
`--print-case` writing the case of any scenario or run file back out (warpsph.case)."""

import json

import numpy as np
import pytest

from warpsph import RunFile
from warpsph.case import case_text, read_case, scene_from_toml
from warpsph.catalogue import build_scene, scenario_names
from warpsph.cli import main


def scene_dict(scene) -> dict:
    return json.loads(scene.to_json())


@pytest.mark.parametrize("name", scenario_names())
def test_every_scenario_round_trips_through_its_case(name):
    scene = build_scene(name, [])
    again = scene_from_toml(case_text(scene, name), "case")
    assert scene_dict(again) == scene_dict(scene)


MINIMAL = """
# warpsph case: a small tank
dx = 0.05
end_time = 0.1
output_interval = 0.05

[[fluids]]
[fluids.fluid]
rest_density = 1000.0
[fluids.fluid.eos]
max_speed = 3.2
[fluids.fluid.artificial_viscosity]
q1 = 0.05
[fluids.shape]
type = "Box"
lo = [0.0, 0.0]
hi = [0.5, 0.3]

[[bodies]]
name = "tank"
record_force = true
[bodies.shape]
type = "Tank"
lo = [0.0, 0.0]
hi = [0.5, 0.5]
"""


def test_a_hand_written_case_runs_and_prints_back(tmp_path, capsys):
    case = tmp_path / "small_tank.toml"
    case.write_text(MINIMAL)
    scene = read_case(case)
    # without a [formulation] table the default preset applies and the case's values win:
    assert scene.formulation.name == "delta-plus"
    av = scene.fluids[0].fluid.artificial_viscosity
    assert av.q1 == 0.05 and av.q2 == 0.02  # q1 as written, q2 the preset's
    assert scene.fluids[0].fluid.eos.max_speed == 3.2
    assert main(["run", str(case), "--out", str(tmp_path), "--quiet"]) == 0
    run_file = tmp_path / "small_tank.h5"
    run = RunFile(run_file)
    assert run.frame_count == 3 and run.series_names()["force"] == ["tank"]
    assert scene_dict(run.scene) == scene_dict(scene.validate())
    capsys.readouterr()
    assert main(["run", str(run_file), "--print-case"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("# warpsph case: the scene of small_tank.h5")
    assert scene_dict(scene_from_toml(printed)) == scene_dict(run.scene)


def test_a_case_runs_bit_for_bit_as_its_scenario(tmp_path, capsys):
    sets = ["--dx", "0.05", "--t-end", "0.05", "--set", "output_interval=0.05"]
    assert main(["run", "hydrostatic_tank", "--print-case", *sets]) == 0
    case = tmp_path / "tank.toml"
    case.write_text(capsys.readouterr().out)
    quiet = ["--quiet", "--no-report"]
    assert main(["run", "hydrostatic_tank", *sets, "--out", str(tmp_path / "a"), *quiet]) == 0
    assert main(["run", str(case), "--out", str(tmp_path / "b"), *quiet]) == 0
    a = RunFile(tmp_path / "a" / "hydrostatic_tank.h5").frame(-1)
    b = RunFile(tmp_path / "b" / "tank.h5").frame(-1)
    assert a.step == b.step
    for key in ("x", "v", "rho", "id"):
        assert np.array_equal(a[key], b[key])


def test_set_applies_to_a_case(tmp_path):
    case = tmp_path / "c.toml"
    case.write_text(MINIMAL)
    scene = build_scene(case, ["formulation=ls-dyna", "q2=0.1", "dx=0.025"], t_end=0.2)
    assert scene.formulation.name == "ls-dyna" and scene.dx == 0.025 and scene.end_time == 0.2
    assert scene.fluids[0].fluid.artificial_viscosity.q2 == 0.1


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("dx = [0.05\n", "bad.toml: not valid TOML"),
        ("dxx = 0.05\n", "bad.toml: dxx: unknown key of Scene; allowed dim, dx,"),
        ("[[fluids]]\nfoo = 1\n", "bad.toml: fluids[0].foo: unknown key of FluidBlock"),
        ("[[fluids]]\n[fluids.shape]\nlo = [0, 0]\n", "bad.toml: fluids[0].fluid=None: allowed"),
        (
            "[[fluids]]\n[fluids.fluid]\n[fluids.shape]\nlo = [0, 0]\n",
            "bad.toml: fluids[0].shape.type=None: allowed a type naming the option (Box, Tank",
        ),
        ('[[probes]]\ntype = "Gauge"\n', "bad.toml: probes[0].type='Gauge': allowed"),
        ('formulation = "fast"\n', "bad.toml: formulation='fast': allowed ls-dyna or delta-plus"),
        ("dx = -1.0\n", "dx=-1.0: allowed"),
    ],
)
def test_a_bad_case_fails_in_one_line(tmp_path, capsys, text, expected):
    case = tmp_path / "bad.toml"
    case.write_text(text)
    assert main(["run", str(case), "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err.strip()
    assert expected in error and "\n" not in error
    assert not (tmp_path / "bad.h5").exists()


def test_a_run_file_is_not_a_scene(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text(MINIMAL)
    assert main(["run", str(case), "--out", str(tmp_path), "--quiet", "--no-report"]) == 0
    capsys.readouterr()
    assert main(["run", str(tmp_path / "c.h5")]) == 2
    assert "a run file; allowed --restart" in capsys.readouterr().err
    assert main(["show", str(case)]) == 0
    shown = capsys.readouterr().out
    assert shown.startswith("c: a small tank") and "dx                     0.05" in shown


def test_a_case_names_its_mesh_files_from_its_own_folder(tmp_path, monkeypatch):
    trimesh = pytest.importorskip("trimesh")
    folder = tmp_path / "case"
    folder.mkdir()
    trimesh.creation.icosphere(subdivisions=2, radius=0.1).export(folder / "drop.stl")
    (folder / "drop.toml").write_text(
        "dim = 3\ndx = 0.025\nend_time = 0.01\noutput_interval = 0.01\n"
        "gravity = [0.0, 0.0, -9.81]\n"
        "[[fluids]]\n[fluids.fluid.eos]\nmax_speed = 2.0\n"
        '[fluids.shape]\ntype = "Mesh"\npath = "drop.stl"\noffset = [0.2, 0.2, 0.2]\n'
        '[[bodies]]\nname = "tank"\n[bodies.shape]\ntype = "Tank"\n'
        "lo = [0.0, 0.0, 0.0]\nhi = [0.4, 0.4, 0.4]\n"
    )
    monkeypatch.chdir(tmp_path)  # not the case's folder
    scene = build_scene(folder / "drop.toml", [])
    mesh = scene.fluids[0].shape
    assert mesh.path == str(folder / "drop.stl") and len(mesh.sha256) == 64
    from warpsph import run

    result = run(scene, out=tmp_path / "drop.h5", quiet=True)
    # a ball of radius 0.1 m on the dx = 0.025 m lattice: about 4/3 pi r^3 / dx^3 = 268 particles
    assert abs(result.fluid_particles * 0.025**3 / (4 / 3 * np.pi * 0.1**3) - 1) < 0.15
    assert result.steps > 0
