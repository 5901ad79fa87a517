"""Dry dam break (Martin & Moyce 1952) at a coarse resolution (a / 20): the front lies between the
experiment and Ritter's frictionless bound, and within 10 % of Table 2 for 1 <= T <= 2.5 once the
experiment's clock is delayed by the fitted gate-release lag (at most 0.35 in T, 19 ms); the raw
front runs 13-20 % ahead at every resolution (docs/validation.md), so the raw bound here is 20 %.
The residual column follows Table 6 within 10 %.
"""

import json

import numpy as np
from warpsph.scenarios import dam_break_dry_2d as scenario

from warpsph.cli import main


def test_dry_dam_break_front_and_column(tmp_path, capsys):
    a = scenario.COLUMN_WIDTH
    code = main(["run", "dam_break_dry_2d", "--dx", str(a / 20), "--quiet", "--out", str(tmp_path)])
    assert code == 0
    printed = capsys.readouterr().out  # each judged figure with its reference and target
    assert "front Z(T), raw clock, worst point" in printed and "target |·| ≤ 5 %" in printed
    metrics = json.loads((tmp_path / "dam_break_dry_2d_metrics.json").read_text())
    assert metrics["below_ritter"]
    table2 = scenario.read_data("martin_moyce1952_table2_front_n2.csv")
    experiment = np.interp(metrics["front_T"], table2["T"], table2["Z"])
    front = np.array(metrics["front_Z"])
    assert np.all(front >= experiment)  # frictionless SPH, no gate: ahead of the experiment
    assert np.all(front <= 1.0 + 2.0 * np.array(metrics["front_T"]))  # behind Ritter
    assert metrics["front_max_rel_error"] < 0.20
    assert 0.0 < metrics["front_lag_T"] < 0.35
    assert metrics["front_aligned_max_rel_error"] < 0.10
    # the primary figure: the front speed dZ/dT over 1.4 <= T <= 2.5, free of the time origin
    # (docs/accuracy.md: 1.6-3.2 % at a/20-a/60, both presets; the tolerance 5 %)
    assert metrics["front_speed_rel_error"] < 0.05
    assert metrics["height_max_rel_error"] < 0.10
    for name in ("front", "height", "pressure_t0.108s"):
        assert (tmp_path / f"dam_break_dry_2d_{name}.png").stat().st_size > 10_000
