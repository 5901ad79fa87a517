"""Wet-bed dam break (Janosi 2004) at a coarse resolution: the gate really moves and holds the
water until it lifts; the front lies between the experiment and Ritter's dry-bed front; the
report writes its metrics and pictures.

At 0.281 s the front lies within the experimental band (the suggested +-0.02 m or 10 %, whichever
is larger; measured +1.1 cm, with one wall state per side of the gate as without); the largest
error over the three photographs to 0.3 s, after delaying the experiment's clock by the fitted
lag (at most 0.1 s), stays below 0.05 m (measured 0.036 m, lag 0.057 s; 0.022 m, 0.047 s with one
shared gate state: at this dx the front at 0.219 s sits 5 cm ahead where the plunging tongue
has reconnected, 0.8 cm without, and the three-point lag fit follows it).
"""

import json

import numpy as np
import pytest
from warpsph.scenarios import dam_break_wet_2d as scenario

from warpsph import FLUID, RunFile
from warpsph.cli import main


def test_wet_bed_gate_front_and_report(tmp_path, capsys):
    dx = 0.0095
    code = main(
        [
            "run",
            "dam_break_wet_2d",
            "--dx",
            str(dx),
            "--t-end",
            "0.3",
            "--quiet",
            "--set",
            "bed_depth=0.038",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out  # each judged figure with its reference and target
    assert "front position, worst snapshot" in printed and "(vs the photographs)" in printed
    metrics = json.loads((tmp_path / "dam_break_wet_2d_metrics.json").read_text())
    assert metrics["bore_speed_window_s"] == [0.2, 0.55]  # a run too short for the formed bore
    run_file = tmp_path / "dam_break_wet_2d.h5"
    run = RunFile(run_file)
    gate = run.body_names.index("gate")
    frames = run.frames()
    start = frames[0].fields("x", "body", "id")
    gate0 = start["x"][start["body"] == gate, 1].min()
    reservoir_ids = start["id"][(start["body"] == FLUID) & (start["x"][:, 0] < 0.38)]
    gate_end = 0.38 + 3 * dx
    times = []
    for frame in frames:
        t = frame.time
        data = frame.fields("x", "body", "id")
        x, body, ids = data["x"], data["body"], data["id"]
        gate_bottom = x[body == gate, 1].min() - 0.5 * dx
        assert abs(gate_bottom - (gate0 - 0.5 * dx + 1.5 * t)) < 1e-4  # lifted at 1.5 m/s
        passed = np.isin(ids, reservoir_ids) & (x[:, 0] > gate_end)
        if t < 0.1:  # before the gate clears the water: only under it, never through it
            assert np.all(x[passed, 1] < gate_bottom + 2 * dx)
        times.append(t)
    assert np.all(np.isin(scenario.SNAPSHOTS[:3], np.round(times, 9)))  # snapshot frames
    metrics = json.loads((tmp_path / "dam_break_wet_2d_metrics.json").read_text())
    fronts = np.array(metrics["front_from_gate_m"])
    measured = fronts - np.array(metrics["front_error_m"])
    ritter = 2.0 * np.sqrt(9.81 * 0.15) * np.array(metrics["snapshot_t"])
    assert np.all(fronts >= measured) and np.all(fronts <= ritter)
    assert all(np.isfinite(metrics["surface_rms_m"]))
    k = metrics["snapshot_t"].index(0.281)
    band = max(0.02, 0.1 * measured[k])
    assert abs(metrics["front_error_m"][k]) < band
    lag = metrics["front_lag_s"]
    assert 0.0 < lag < 0.1
    _, t_frames, positions = scenario.fronts(run_file)
    aligned = np.interp(np.array(metrics["snapshot_t"]) - lag, t_frames, positions)
    assert np.abs(aligned - measured).max() < 0.05
    assert (tmp_path / "dam_break_wet_2d_front.png").stat().st_size > 10_000
    assert (tmp_path / "dam_break_wet_2d_pressure_t0.281s.png").is_file()


def test_main_job_bore_runs_at_stokers_speed_once_formed(tmp_path):
    """The main job (d = 18 mm) at dx = 10 mm to its default 1.0 s, default preset: the bore
    (where the connected column crosses halfway from the bed to Stoker's h_m) fitted over
    0.4 <= t <= 1.0 s, once it has formed, runs within 10 % of Stoker's speed for the depths the
    lattice holds (measured +6.2 %, standard error 2.2 %) and within 3 cm of Stoker's line on
    average (measured -0.05 cm); the early fit, 0.2 <= t <= 0.55 s, is faster (measured +11.5 %):
    the bore forms 6-7 cm behind Stoker's line and catches up by 0.4 s (docs/accuracy.md)."""
    code = main(["run", "dam_break_wet_2d", "--dx", "0.01", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    metrics = json.loads((tmp_path / "dam_break_wet_2d_metrics.json").read_text())
    assert metrics["bore_speed_window_s"] == [0.4, 1.0]
    assert abs(metrics["bore_speed_rel_error"]) < 0.10
    assert metrics["bore_speed_stderr"] < 0.05 * metrics["bore_speed"]
    assert abs(metrics["bore_minus_stoker_late_m"]) < 0.03
    assert metrics["bore_speed_early"] > metrics["bore_speed"]
    speed, error, n = scenario.fitted_speed(
        np.array([0.0, 0.1, 0.2, 0.3]), np.array([1.0, 1.2, 1.4, 1.6]), (0.0, 0.3)
    )
    assert (speed, n) == (pytest.approx(2.0), 4) and error == pytest.approx(0.0, abs=1e-9)
