"""The warpsph / PySPH ratio table of ``pysph_compare.sh`` (Markdown, best run of each).

Usage: python pysph_table.py pysph.jsonl warpsph_1thread/bench.json warpsph_2thread/bench.json
"""

import json
import sys


def main(pysph_path, *bench_paths):
    pysph = {}
    for line in open(pysph_path):
        if line.strip():
            r = json.loads(line)
            key = (r["fluid"], r["threads"])
            pysph[key] = max(pysph.get(key, 0.0), r["particle_steps_per_s"])
    warpsph = {}
    for path in bench_paths:
        for r in json.load(open(path)):
            warpsph[(r["size"], r["threads"])] = r
    print(
        "| fluid particles | warpsph 1 thread | warpsph 2 threads | PySPH serial | PySPH 2 threads"
        " | warpsph 1 thr / PySPH serial | warpsph 2 thr / PySPH serial"
        " | warpsph 2 thr / PySPH 2 thr |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for fluid in sorted({k[0] for k in pysph}):
        one, two = warpsph[(fluid, 1)], warpsph[(fluid, 2)]
        serial, omp = pysph[(fluid, 1)], pysph[(fluid, 2)]
        a, b = one["particle_steps_per_s"], two["particle_steps_per_s"]
        print(
            f"| {fluid} ({one['particles']} total) | {a:.3g} | {b:.3g} | {serial:.3g} | {omp:.3g}"
            f" | {a / serial:.2f} | {b / serial:.2f} | {b / omp:.2f} |"
        )


if __name__ == "__main__":
    main(*sys.argv[1:])
