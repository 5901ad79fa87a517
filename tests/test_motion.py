"""Prescribed motions beyond Translate (``warpsph.motions``: Oscillate, Rotate, Tabulated).

* Device positions and velocities of each motion's wall particles against the analytic x(t),
  v(t), written out here independently of ``motions.place``, at a few times (rotation: the
  rotation matrix and omega x r): within 2e-6 m and 2e-5 m/s (float32 placement of O(1) m
  coordinates; velocities from float64 time).
* The fitted domain holds the swept path; a motion leaving a given domain is refused.
* JSON and TOML round trips; bad input: one line naming the option, value and range.
* Restart of an Oscillate body continues bit for bit.
* A tiny wave-maker run: its gauge shows waves of the paddle's period within 5 % (a coarse
  d/dx = 6 run: the height is not checked there, its error is resolution, docs/validation.md).
"""

import math

import numpy as np
import pytest
from helpers import by_id

from warpsph import Box, Fluid, Oscillate, Rotate, Scene, SolidBox, Tabulated, Tank
from warpsph.case import case_text, scene_from_toml
from warpsph.errors import SceneError
from warpsph.model import build_model
from warpsph.solver import Solver

TABLE = ((0.0, 0.0, 0.0, 0.0), (0.04, 0.004, -0.002, 0.05), (0.1, -0.003, 0.003, -0.08))


def ramp_cosine(tau, ramp):
    u = min(tau / ramp, 1.0)
    r = 0.5 * (1.0 - math.cos(math.pi * u))
    dr = 0.5 * math.pi / ramp * math.sin(math.pi * u) if u < 1.0 else 0.0
    return r, dr


def exact(name: str, x0: np.ndarray, t: float):
    """(x, v) of the three test bodies at t, from the motions' definitions."""
    if name == "piston":  # Oscillate((0.01, 0.005), 5 Hz, ramp 0.05 s cosine, start 0.01)
        tau = max(t - 0.01, 0.0)
        r, dr = ramp_cosine(tau, 0.05)
        w = 2.0 * math.pi * 5.0
        s = r * math.sin(w * tau)
        ds = dr * math.sin(w * tau) + r * w * math.cos(w * tau) if t >= 0.01 else 0.0
        a = np.array([0.01, 0.005])
        return x0 + a * s, np.broadcast_to(a * ds, x0.shape)
    if name == "flap":  # Rotate about (0.8, 0.05), 0.1 rad, 4 Hz, phase 0.3
        c = np.array([0.8, 0.05])
        w = 2.0 * math.pi * 4.0
        theta = 0.1 * math.sin(w * t + 0.3)
        omega = 0.1 * w * math.cos(w * t + 0.3)
        rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
        r = (x0 - c) @ rot.T
        return c + r, omega * np.column_stack([-r[:, 1], r[:, 0]])
    rows = np.array(TABLE)  # Tabulated with angle about (0.3, 0.35): held after the last row
    d = np.array([np.interp(t, rows[:, 0], rows[:, k]) for k in (1, 2)])
    theta = np.interp(t, rows[:, 0], rows[:, 3])
    k = 0 if t < rows[1, 0] else 1
    span = rows[k + 1, 0] - rows[k, 0]
    held = 0.0 if t >= rows[-1, 0] else 1.0
    v = held * (rows[k + 1, 1:3] - rows[k, 1:3]) / span
    omega = held * (rows[k + 1, 3] - rows[k, 3]) / span
    c = np.array([0.3, 0.35])
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    r = (x0 - c) @ rot.T
    return c + d + r, v + omega * np.column_stack([-r[:, 1], r[:, 0]])


def three_bodies(dim_end=0.2):
    scene = Scene(dim=2, dx=0.02, end_time=dim_end, output_interval=dim_end)
    scene.add_fluid(Fluid.water(max_speed=1.0), Box((0.06, 0.0), (0.5, 0.1)))
    scene.add_walls(Tank((0.0, 0.0), (1.0, 0.5)))
    piston = Oscillate((0.01, 0.005), 5.0, start=0.01, ramp=0.05)
    scene.add_wall(SolidBox((0.0, 0.0), (0.04, 0.3), hollow=False), "piston", piston)
    flap = Rotate((0.8, 0.05), 0.1, 4.0, phase=0.3)
    scene.add_wall(SolidBox((0.78, 0.06), (0.82, 0.3), hollow=False), "flap", flap)
    table = Tabulated(TABLE, angle=True, centre=(0.3, 0.35))
    scene.add_wall(SolidBox((0.24, 0.3), (0.36, 0.4), hollow=False), "lid", table)
    return scene


def test_device_positions_and_velocities_follow_each_motion():
    model = build_model(three_bodies())
    f = model.features
    assert f.kinematic_walls and f.oscillating_walls and f.tabulated_walls and f.rotating_walls
    assert not f.moving_walls  # no Translate: its code is not compiled
    solver = Solver(model, device="cpu", threads=1)
    solver.prepare()
    rest = model.tables["wall_rest"]
    names = [b.name for b in model.scene.bodies]
    for t in (0.0, 0.03, 0.07, 0.13):
        solver.advance_to(t if t > 0 else 1e-12)
        fields = by_id(solver.fields())
        for name in ("piston", "flap", "lid"):
            mine = fields["body"] == names.index(name)
            x0 = rest[fields["id"][mine] - model.fluid_count]
            x, v = exact(name, x0, solver.time if t > 0 else 0.0)
            assert np.abs(fields["x"][mine] - x).max() < 2e-6, (name, t)
            assert np.abs(fields["v"][mine] - v).max() < 2e-5, (name, t)


def test_the_fitted_domain_holds_the_swept_path_and_a_given_one_must():
    model = build_model(three_bodies())
    flap = model.tables["wall_rest"][model.bodies[model.fluid_count :] == 2]
    reach = np.linalg.norm(flap - (0.8, 0.05), axis=1).max()
    assert model.domain_hi[0] >= 0.8 + reach * math.sin(0.1)  # the flap's swing fits
    scene = three_bodies()
    scene.domain = ((-0.1, -0.1), (0.95, 0.6))  # the piston fits, the flap's wall does not
    scene.bodies[0].shape = Tank((0.0, 0.0), (0.7, 0.5))
    scene.bodies[2].motion.amplitude = 1.2  # rad: swings out of the box
    with pytest.raises(SceneError, match=r"^bodies\[2\]\.motion='Rotate': allowed a path inside"):
        build_model(scene)


def test_motions_round_trip_through_json_and_toml(tmp_path):
    from warpsph.case import read_case

    scene = three_bodies()
    again = Scene.from_json(scene.to_json())
    assert again.to_json() == scene.to_json()
    assert [type(b.motion) for b in again.bodies] == [type(None), Oscillate, Rotate, Tabulated]
    assert again.bodies[3].motion.rows == TABLE
    assert scene_from_toml(case_text(scene)).to_json() == scene.to_json()
    csv = tmp_path / "table.csv"  # a CSV with a header, named relative to the case file
    csv.write_text("t,x,y,angle\n" + "\n".join(",".join(map(str, r)) for r in TABLE) + "\n")
    assert Tabulated.from_csv(csv, angle=True, centre=(0.3, 0.35)).rows == TABLE
    scene.bodies[3].motion = Tabulated(angle=True, centre=(0.3, 0.35), path="table.csv")
    case = tmp_path / "case.toml"
    case.write_text(case_text(scene))
    motion = read_case(case).bodies[3].motion
    assert motion.path == str(csv) and np.array_equal(motion.table(), np.array(TABLE))


BAD = [
    (Oscillate((0.01,), 1.0), "bodies[2].motion.amplitude=(0.01,): allowed 2 finite numbers (m)"),
    (Oscillate((0.01, 0.0), 0.0), "bodies[2].motion.frequency=0.0: allowed a number in (0, 1e4]"),
    (Oscillate((0.01, 0.0), 1.0, ramp=-1.0), "bodies[2].motion.ramp=-1.0: allowed a number >= 0"),
    (Oscillate((0.01, 0.0), 1.0, ramp_shape="s"), "bodies[2].motion.ramp_shape='s': allowed lin"),
    (Oscillate((0.01, 0.0), 1.0, start=0.5, end=0.2), "bodies[2].motion.end=0.2: allowed a num"),
    (Oscillate((0.0, 0.0), 1.0, angle_amplitude=0.1), "bodies[2].motion.centre=None: allowed 2"),
    (Rotate((0.5, 0.1), 7.0, 1.0), "bodies[2].motion.amplitude=7.0: allowed a number in [-2 pi"),
    (Rotate((0.5, 0.1), 0.1, 1.0, axis=(0, 0, 1)), "bodies[2].motion.axis=(0, 0, 1): allowed None"),
    (
        Tabulated(((0.0, 0.0, 0.0),)),
        "bodies[2].motion.rows='1 rows x 3 columns': allowed at least 2",
    ),
    (
        Tabulated(((0.0, 0, 0), (0.0, 1, 0))),
        "bodies[2].motion.rows='t=0.0 at row 1': allowed times",
    ),
    (Tabulated(path="/nonexistent.csv"), "bodies[2].motion.path='/nonexistent.csv': allowed rows"),
]


@pytest.mark.parametrize("motion, message", BAD)
def test_bad_motions_are_refused_with_one_line(motion, message):
    scene = three_bodies()
    scene.bodies[2].motion = motion
    with pytest.raises(SceneError) as error:
        scene.validate()
    text = str(error.value)
    assert "\n" not in text and text.startswith(message), text


@pytest.mark.filterwarnings("ignore::warpsph.model.LatticeWarning")
def test_an_oscillating_body_restarts_bit_for_bit(tmp_path):
    from warpsph.cli import main
    from warpsph.recorder import read_frame

    whole, split = tmp_path / "whole", tmp_path / "split"
    common = ["--dx", "0.05", "--quiet", "--no-report", "--set", "output_interval=0.05"]
    common += ["--set", "length=1.8"]
    assert main(["run", "wave_maker_2d", "--t-end", "0.3", "--out", str(whole), *common]) == 0
    assert main(["run", "wave_maker_2d", "--t-end", "0.15", "--out", str(split), *common]) == 0
    first = split / "wave_maker_2d.h5"
    assert main(["run", "--restart", str(first), "--t-end", "0.3", "--quiet", "--no-report"]) == 0
    a = read_frame(whole / "wave_maker_2d.h5")
    b = read_frame(split / "wave_maker_2d_restart.h5")
    assert a["time"] == b["time"] == 0.3 and a["step"] == b["step"]
    for name in ("x", "v", "rho", "id"):
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.filterwarnings("ignore::warpsph.model.LatticeWarning")
def test_a_tiny_wave_maker_makes_waves_of_the_paddle_period():
    """d/dx = 6, 1.8 m of water, the gauge at 2 d: the zero up-crossing period within 5 % of
    the paddle's T = 0.95 s over 2.0-3.9 s (the ramp is over at 1.9 s), and a wave at least a
    third of Biesel's height (a coarse run; the height's error is resolution: docs/validation.md
    measures it at d/dx = 20-40)."""
    from warpsph.scenarios import wave_maker_2d as scenario

    from warpsph.catalogue import build_scene

    scene = build_scene("wave_maker_2d", ["length=1.8"], dx=0.05, t_end=3.9)
    solver = Solver(build_model(scene), device="cpu")
    solver.prepare()
    solver.advance_to(3.9)
    rows = solver.take_series()[("probes", "gauge_2.0d")]
    found = scenario.measure(rows[:, 0], rows[:, 1], (2.0, 3.9))
    assert found["waves"] >= 1, found
    assert abs(found["period"] / 0.95 - 1.0) < 0.05, found
    kd = scenario.wave_number(0.95, 0.3) * 0.3
    assert found["height"] > 0.02 * scenario.piston_height_ratio(kd) / 3.0, found


def test_translate_scenes_compile_and_allocate_none_of_the_new_motions():
    """A Translate body compiles the drift only; an Oscillate body the sinusoid without the
    rotation or the table (generated C++ of ``advance``, allocated tables)."""
    from test_specialisation import allocated, generated_source, prepared

    from warpsph import Translate

    scene = three_bodies()
    scene.bodies = scene.bodies[:2]
    scene.bodies[1].motion = Translate((0.1, 0.0), 0.0, 0.05)
    solver = prepared(scene)
    source = generated_source(solver.kernels.advance)
    assert "body_window" in source and "motion_kind" not in source
    assert not {n for n in allocated(solver) if n.startswith("motion_") or n == "wall_rest"}
    scene.bodies[1].motion = Oscillate((0.01, 0.0), 5.0)
    solver = prepared(scene)
    source = generated_source(solver.kernels.advance)
    assert "motion_frequency" in source and "body_window" not in source
    assert "motion_row_time" not in source and "motion_axis" not in source
    assert "motion_axis" not in allocated(solver) and "wall_rest" in allocated(solver)


def test_a_3d_body_rotates_about_its_axis_on_the_device():
    """Rotate about the unit axis (1, 1, 0)/sqrt 2 through (0.3, 0.3, 0.2): Rodrigues' rotation
    and omega k x r, against the rotation matrix of scipy-free numpy (2e-6 m, 2e-5 m/s)."""
    scene = Scene(dim=3, dx=0.04, end_time=0.1, output_interval=0.1, gravity=(0.0, 0.0, -9.81))
    scene.add_fluid(Fluid.water(max_speed=1.0), Box((0.0, 0.0, 0.0), (0.2, 0.2, 0.08)))
    scene.add_walls(Tank((0.0, 0.0, 0.0), (0.6, 0.6, 0.48)))
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    motion = Rotate((0.3, 0.3, 0.2), 0.2, 3.0, axis=(1.0, 1.0, 0.0))
    scene.add_wall(SolidBox((0.25, 0.25, 0.2), (0.41, 0.33, 0.28), hollow=False), "box", motion)
    model = build_model(scene)
    solver = Solver(model, device="cpu", threads=1)
    solver.prepare()
    solver.advance_to(0.06)
    f = by_id(solver.fields())
    mine = f["body"] == 1
    r0 = model.tables["wall_rest"][f["id"][mine] - model.fluid_count] - (0.3, 0.3, 0.2)
    w = 2.0 * math.pi * 3.0
    theta, omega = 0.2 * math.sin(w * solver.time), 0.2 * w * math.cos(w * solver.time)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = np.eye(3) + math.sin(theta) * k + (1.0 - math.cos(theta)) * (k @ k)
    r = r0 @ rot.T
    assert np.abs(f["x"][mine] - (0.3, 0.3, 0.2) - r).max() < 2e-6
    assert np.abs(f["v"][mine] - omega * np.cross(axis, r)).max() < 2e-5
