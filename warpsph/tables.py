"""Result files of the suite commands (bench, stability): one JSON document and one CSV table."""

from __future__ import annotations

import csv
import json
from pathlib import Path


def write_results(out, stem: str, document, rows: list) -> list[Path]:
    """Write ``out/stem.json`` (the whole ``document``) and, if there are rows, ``out/stem.csv``
    (one line per row; columns in first-seen order over all rows). Returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.json"]
    paths[0].write_text(json.dumps(document, indent=2) + "\n")
    if rows:
        columns = list(dict.fromkeys(k for row in rows for k in row))
        paths.append(out / f"{stem}.csv")
        with open(paths[1], "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=columns)
            writer.writeheader()
            writer.writerows(rows)
    return paths
