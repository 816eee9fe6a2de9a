#!/usr/bin/env python3
"""The revisit benchmark's table (docs/loop_closure.md): from `dsc loop ... --frames-out F.csv` of
revisit drives (`--revisit-lateral ...`), the frames that have an older frame (>= the exclusion
window) within 10 m, by the distance of the nearest one (offset band): how many get a correct
loop (relative pose within 0.5 m / 2 degrees of the truth), and every wrong loop anywhere.

    tools/experiments/revisit_benchmark.py NAME=F.csv [NAME=F.csv ...]
"""
import csv
import statistics
import sys

BANDS = [(0.0, 3.0), (3.0, 6.0), (6.0, 10.0)]


def table(name, rows):
    cells, errors, wrong, loops = [], [], 0, 0
    for lo, hi in BANDS:
        band = [r for r in rows if lo <= float(r["nearest_m"]) < hi]
        ok = sum(r["correct"] == "1" for r in band)
        cells.append(f"{ok / len(band):.3f} ({ok}/{len(band)})" if band else "-")
    for r in rows:
        if r["reported"] == "1":
            loops += 1
            wrong += r["correct"] != "1"
            if r["correct"] == "1":
                errors.append(float(r["error_m"]))
    med = f"{statistics.median(errors):.3f}" if errors else "-"
    print(f"| {name} | " + " | ".join(cells) + f" | {loops} | {wrong} | {med} |")


def main(args):
    print("| drive | recall 0-3 m | recall 3-6 m | recall 6-10 m | loops | wrong | median error (m) |")
    print("|---|---|---|---|---|---|---|")
    pooled = []
    for a in args:
        name, _, path = a.partition("=")
        with open(path) as f:
            rows = list(csv.DictReader(f))
        pooled += rows
        table(name, rows)
    if len(args) > 1:
        table("pooled", pooled)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
