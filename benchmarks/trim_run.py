"""Copy a run file keeping only the frames nearest given times (all series and attributes kept):
a small file to carry off a machine, which `warpsph` reads like the original.

    python benchmarks/trim_run.py RUN.h5 SMALL.h5 --times 0.4 2.0
"""

import argparse

import h5py


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("source")
    parser.add_argument("target")
    parser.add_argument("--times", type=float, nargs="+", required=True)
    args = parser.parse_args()
    with h5py.File(args.source) as src, h5py.File(args.target, "w") as dst:
        for key, value in src.attrs.items():
            dst.attrs[key] = value
        if "series" in src:
            src.copy("series", dst)
        names = sorted(src["frames"])
        keep = {
            min(names, key=lambda n: abs(src["frames"][n].attrs["time"] - t)) for t in args.times
        }
        frames = dst.create_group("frames")
        for key, value in src["frames"].attrs.items():
            frames.attrs[key] = value
        for name in sorted(keep):
            src.copy(f"frames/{name}", frames)
    print(f"wrote {args.target}: frames {sorted(keep)}")


if __name__ == "__main__":
    main()
