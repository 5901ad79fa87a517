"""`warpsph bench` on a tiny size: it runs both cases and writes its table."""

import json

from warpsph.cli import main


def test_bench_tiny_writes_its_file(tmp_path, capsys):
    argv = ["bench", "--sizes", "600", "--steps", "5", "--phase-steps", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert "particle-steps/s" in capsys.readouterr().out
    rows = json.loads((tmp_path / "bench.json").read_text())
    assert [r["case"] for r in rows] == ["dam_break_2d", "dam_break_3d"]
    for r in rows:
        assert r["particles"] > r["fluid_particles"] > 0 and r["steps"] == 5
        assert r["particle_steps_per_s"] > 0 and r["device_bytes_per_particle"] > 0
        assert r["ms_interaction_pass"] > 0 and r["ms_grid_and_reorder"] > 0
    assert (tmp_path / "bench.csv").read_text().startswith("case,size,device")
    assert main(["bench", "nope"]) == 2
