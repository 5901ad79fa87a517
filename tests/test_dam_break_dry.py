"""Dry dam break (Martin & Moyce 1952) at a coarse resolution (a / 20): the front lies between the
experiment and Ritter's frictionless bound, the residual column follows Table 6 within 10 %.

The 10 % band on Z(T) that issue 4 asks for is not met yet (the front runs 10-20 % ahead of
the experiment, docs/validation.md); this test pins what holds.
"""

import json

import numpy as np
from warpsph.scenarios import dam_break_dry_2d as scenario

from warpsph.cli import main


def test_dry_dam_break_front_and_column(tmp_path, capsys):
    a = scenario.COLUMN_WIDTH
    code = main(["run", "dam_break_dry_2d", "--dx", str(a / 20), "--quiet", "--out", str(tmp_path)])
    assert code == 0
    assert "front_max_rel_error" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "dam_break_dry_2d_metrics.json").read_text())
    assert metrics["below_ritter"]
    table2 = scenario.read_data("martin_moyce1952_table2_front_n2.csv")
    experiment = np.interp(metrics["front_T"], table2["T"], table2["Z"])
    front = np.array(metrics["front_Z"])
    assert np.all(front >= experiment)  # frictionless SPH, no gate: ahead of the experiment
    assert np.all(front <= 1.0 + 2.0 * np.array(metrics["front_T"]))  # behind Ritter
    assert metrics["height_max_rel_error"] < 0.10
