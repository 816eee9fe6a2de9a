#!/usr/bin/env python3
"""Mean F1max of each method over the six validation drives,
per condition, from runs of tools/experiments/validation_drives.sh made with EVAL_ARGS: OUT_H (HDL-64E with --rotate: as recorded and
rotated), OUT_V (--sensor vlp16), OUT_O (--sensor os1-64).

    tools/experiments/validation_conditions.py OUT_H OUT_V OUT_O
"""
import sys

from eval_run import read_f1max_table, read_robustness_table

DRIVES = ["city11", "city12", "city13", "loopA", "loopB", "loopC"]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    out_h, out_v, out_o = sys.argv[1:]
    scores = {}  # method -> condition -> [F1max per drive]
    for cond, out in (("H", out_h), ("V", out_v), ("O", out_o)):
        for d in DRIVES:
            for m, row in read_f1max_table(f"{out}/{d}").items():
                scores.setdefault(m, {}).setdefault(cond, []).append(row[d][0])
            if cond == "H":
                for m, row in read_robustness_table(f"{out}/{d}").items():
                    scores.setdefault(m, {}).setdefault("R", []).append(row[f"Rot {d}"])
    print("| method | H (HDL-64E) | R (HDL-64E, random yaw) | V (VLP-16) | O (OS1-64) | mean of 24 |")
    print("|---|---|---|---|---|---|")
    for m, conds in scores.items():
        cells, every = [], []
        for c in "HRVO":
            v = conds.get(c, [])
            every += v
            cells.append(f"{sum(v) / len(v):.4f}" if len(v) == 6 else "–")
        mean = f"{sum(every) / len(every):.4f}" if len(every) == 24 else "–"
        print(f"| {m} | " + " | ".join(cells) + f" | {mean} |")


if __name__ == "__main__":
    main()
