#!/usr/bin/env python3
"""Independent F1max / EP of SSC-style `score label` files (pure Python, no numpy).

A second path next to the C++ metrics (dsc_eval): sort by score, sweep the distinct score values
from the highest, count TP/FP; F1 = 2PR/(P+R); EP = (P_R0 + R_P100) / 2 with R_P100 = 0 when the
precision at the highest threshold is below 1. Prints one line per file:
    FILE positives negatives f1max ep
Usage: score_label_check.py OUT/scores/none/sc/*.txt
"""
import math
import sys


def metrics(rows):
    rows.sort(key=lambda r: -r[0])
    pos = sum(l for _, l in rows)
    tp = fp = 0
    f1max = 0.0
    p_r0 = None
    r_p100 = 0.0
    i = 0
    while i < len(rows):
        s = rows[i][0]
        while i < len(rows) and rows[i][0] == s:  # a run of equal scores is one threshold
            tp += rows[i][1]
            fp += 1 - rows[i][1]
            i += 1
        p = tp / (tp + fp)
        r = tp / pos if pos else 1.0
        if p_r0 is None:
            p_r0 = p
        if p + r > 0:
            f1max = max(f1max, 2 * p * r / (p + r))
        if p == 1.0:
            r_p100 = max(r_p100, r)
    if p_r0 < 1.0:
        r_p100 = 0.0
    return pos, len(rows) - pos, f1max, (p_r0 + r_p100) / 2


def main():
    for path in sys.argv[1:]:
        rows = []
        with open(path) as f:
            for line in f:
                parts = line.split()
                if not parts:
                    continue
                s = float(parts[0])
                rows.append((-math.inf if math.isnan(s) else s, int(parts[1])))
        pos, neg, f1, ep = metrics(rows)
        print(f"{path} {pos} {neg} {f1:.6f} {ep:.6f}")


if __name__ == "__main__":
    main()
