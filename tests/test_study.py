"""`warpsph study` on a tiny ladder: the runs, the CSV columns, the fitted orders and the plot."""

import csv
import json
import math

import pytest
from warpsph.scenarios import dam_break_dry_2d as scenario

from warpsph.cli import main
from warpsph.scene import SceneError
from warpsph.study import RUN_COLUMNS, observed_order, parse_variants


def test_study_writes_table_csv_and_plot(tmp_path, capsys):
    a = scenario.COLUMN_WIDTH
    argv = ["study", "dam_break_dry_2d", "--dx", str(a / 10), str(a / 14), "--t-end", "0.1"]
    argv += ["--vary", "kernel=wendland_c2,cubic_spline", "--out", str(tmp_path)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "observed order" in printed and "cubic_spline" in printed
    with open(tmp_path / "dam_break_dry_2d_study.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == [*RUN_COLUMNS, *scenario.STUDY["errors"]]
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
    for r in rows:
        assert int(r["particles"]) > 0 and int(r["steps"]) > 0 and float(r["wall_s"]) > 0
        assert 0 < float(r["front_max_rel_error"]) < 1
    summary = json.loads((tmp_path / "dam_break_dry_2d_study.json").read_text())
    assert set(summary["orders"]) == {"kernel=wendland_c2", "kernel=cubic_spline"}
    assert (tmp_path / "dam_break_dry_2d_study.png").stat().st_size > 20_000


def test_observed_order_and_variants():
    assert observed_order([0.1, 0.05, 0.025], [4e-2, 1e-2, 2.5e-3]) == pytest.approx(2.0)
    assert math.isnan(observed_order([0.1], [0.3]))
    assert math.isnan(observed_order([0.1, 0.05], [0.3, None]))
    labels = [label for label, _ in parse_variants(["kernel=a,b", "density=c,d"])]
    assert labels == [
        "kernel=a density=c",
        "kernel=a density=d",
        "kernel=b density=c",
        "kernel=b density=d",
    ]
    assert parse_variants([]) == [("default", [])]
    with pytest.raises(SceneError, match="--vary"):
        parse_variants(["kernel"])


def test_study_rejects_bad_options(capsys):
    assert main(["study", "dam_break_dry_2d", "--levels", "9"]) == 2
    assert "--levels=9: allowed 2..4" in capsys.readouterr().err
    assert main(["study", "dam_break_dry_2d", "--vary", "kernel=nope", "--dx", "0.01"]) == 2
    assert "kernel" in capsys.readouterr().err
