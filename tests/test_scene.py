"""Scene validation (one-line errors before any kernel runs), JSON round trip, CLI."""

import json
import subprocess
import sys

import h5py
import pytest

from warpsph import Box, Fluid, Murnaghan, Plate, Scene, SceneError, Tank
from warpsph.cli import build_scene, main
from warpsph.model import build_model


def base_scene(**options):
    settings = dict(dim=2, dx=0.05, end_time=0.1, output_interval=0.05)
    settings.update(options)
    scene = Scene(**settings)
    scene.add_fluid(Fluid(eos=Murnaghan(max_speed=3.0)), Box((0.0, 0.0), (0.5, 0.5)))
    scene.add_walls(Tank((0.0, 0.0), (0.5, 0.7)))
    return scene


BAD = [
    (dict(dim=4), "dim=4: allowed 2 or 3"),
    (dict(dx=-0.01), "dx=-0.01: allowed a number in [1e-6, 10] m"),
    (dict(cfl=1.5), "cfl=1.5: allowed a number in (0, 1]"),
    (dict(kernel="gaussian"), "kernel='gaussian': allowed wendland_c2 or cubic_spline"),
    (dict(density="magic"), "density='magic': allowed continuity or shepard or summation"),
    (dict(smoothing_ratio=3.0), "smoothing_ratio=3.0: allowed a number in [1, 2] (h/dx)"),
    (dict(precision="float16"), "precision='float16': allowed float32 or float64"),
    (dict(gravity=(0.0, -9.81, 0.0)), "gravity=(0.0, -9.81, 0.0): allowed 2 finite numbers"),
    (dict(shepard_interval=-3), "shepard_interval=-3: allowed an integer in [0, 10000]"),
    (dict(domain=((0.0, 0.0), (0.2, 0.2))), "domain=((0.0, 0.0), (0.2, 0.2)): allowed a box"),
]


@pytest.mark.parametrize(("options", "message"), BAD)
def test_bad_scene_options_fail_with_one_line(options, message):
    with pytest.raises(SceneError) as error:
        build_model(base_scene(**options))
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(message), text


def test_bad_material_and_geometry():
    scene = base_scene()
    scene.fluids[0].fluid.eos = Murnaghan(sound_speed=20.0, max_speed=2.0)
    with pytest.raises(SceneError, match=r"^sound_speed/max_speed=\(20.0, 2.0\): allowed exactly"):
        scene.validate()
    scene = base_scene()
    scene.fluids[0].fluid.artificial_viscosity.q1 = -1.0
    with pytest.raises(SceneError, match=r"^q1=-1.0: allowed a number in \[0, 10\]"):
        scene.validate()
    scene = base_scene()
    scene.add_wall(Plate(x=0.2, bottom=0.0, top=0.3), name="inside")
    with pytest.raises(SceneError, match="lies inside a wall"):
        build_model(scene)
    with pytest.raises(SceneError, match=r"^--set colour=red: unknown option"):
        base_scene().set("colour", "red")
    with pytest.raises(SceneError, match=r"^cfl='fast': allowed a number"):
        base_scene().set("cfl", "fast")


def test_scene_json_round_trip():
    scene = build_scene("dam_break_wet_2d", ["q1=0.1"], dx=0.01)
    again = Scene.from_json(scene.to_json())
    assert again == scene
    assert json.loads(again.to_json())["fluids"][0]["fluid"]["artificial_viscosity"]["q1"] == 0.1


def test_cli_run_writes_hdf5(tmp_path, capsys):
    code = main(
        [
            "run",
            "hydrostatic_tank",
            "--dx",
            "0.05",
            "--t-end",
            "0.05",
            "--out",
            str(tmp_path),
            "--quiet",
            "--set",
            "output_interval=0.01",
            "--set",
            "q2=0.2",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "particle-steps/s" in out and "steps to t = 0.05 s" in out
    with h5py.File(tmp_path / "hydrostatic_tank.h5") as f:
        times = [f["frames"][k].attrs["time"] for k in sorted(f["frames"])]
        assert times == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], abs=1e-12)
        assert times[-1] == 0.05  # output times are hit exactly
        scene = Scene.from_json(f.attrs["scene"])
        assert scene.fluid.artificial_viscosity.q2 == 0.2
        assert f.attrs["device"] == "cpu" and f.attrs["precision"] == "float32"
        frame = f["frames/000005"]
        assert set(frame) == {"x", "v", "a", "rho", "p", "body", "id"}
        assert sorted(frame["id"][:]) == list(range(len(frame["id"])))
        assert f["series/force/tank"].shape[0] == frame.attrs["step"] + 1


def test_cli_usage_errors_exit_2(tmp_path):
    run = [sys.executable, "-m", "warpsph.cli", "run"]
    bad = subprocess.run(
        [*run, "hydrostatic_tank", "--set", "cfl=7", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2
    assert (
        bad.stderr.strip().splitlines()[-1] == "warpsph: error: cfl=7.0: allowed a number in (0, 1]"
    )
    unknown = subprocess.run([*run, "no_such_scene"], capture_output=True, text=True)
    assert unknown.returncode == 2 and "scenario='no_such_scene': allowed" in unknown.stderr
    listing = subprocess.run(
        [sys.executable, "-m", "warpsph.cli", "list"], capture_output=True, text=True
    )
    assert listing.returncode == 0 and "dam_break_wet_2d" in listing.stdout


def test_vector_options_from_the_command_line():
    scene = build_scene("hydrostatic_tank", ["gravity=0,-5", "domain=-0.2,-0.2,0.8,1.0"])
    assert scene.gravity == (0.0, -5.0)
    assert scene.domain == ((-0.2, -0.2), (0.8, 1.0))
    assert build_scene("hydrostatic_tank", ["periodic=true,false"]).periodic == (True, False)
    with pytest.raises(SceneError, match=r"^gravity='0': allowed 2 comma-separated numbers"):
        build_scene("hydrostatic_tank", ["gravity=0"])
    with pytest.raises(SceneError, match=r"^periodic='yes,no': allowed 2 comma-separated booleans"):
        build_scene("hydrostatic_tank", ["periodic=yes,no"])
