"""The packaged reference data (warpsph/reference) is the team's ../shared/validation, unchanged."""

import os
from pathlib import Path

import pytest

from warpsph.analysis import REFERENCE, read_reference

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "validation"


def test_reference_copy_matches_shared_validation():
    if not SHARED.is_dir():
        pytest.skip(f"{SHARED} not beside this checkout (only the packaged copy is available)")
    shared = sorted(p.relative_to(SHARED) for p in SHARED.rglob("*") if p.is_file())
    packaged = sorted(p.relative_to(REFERENCE) for p in REFERENCE.rglob("*") if p.is_file())
    assert shared == packaged
    for relative in shared:
        assert (SHARED / relative).read_bytes() == (REFERENCE / relative).read_bytes(), relative


def test_every_reference_csv_parses():
    files = list(REFERENCE.rglob("*.csv"))
    assert len(files) >= 15
    for path in files:
        table = read_reference(path)
        assert table and all(len(v) > 0 for v in table.values()), os.fspath(path)
