#!/usr/bin/env python3
"""F1max of one method split by the kind of revisit: same direction or reverse.

For one sequence and method of a `dsc eval --out DIR` run, takes the pair list
(DIR/pairs/SEQ.txt) and the scores (DIR/scores/none/METHOD/SEQ.txt) and prints F1max over all
pairs, over the positives whose two headings differ by < 90 degrees (same direction) and over
the rest (reverse), each with every negative. Headings are the camera's forward axis (z) in the
x-z plane of poses.txt. A diagnosis of what a validation drive measures, not a metric to choose
models by after the fact.

  scripts/direction_split_f1.py out/val3/U-2 val-city dsc data/val-city/poses.txt
"""
import math
import sys


def f1max(items, positives):
    """Best F1 over thresholds; items are (score, label), higher score = more similar."""
    items.sort(key=lambda x: -x[0])
    tp = fp = 0
    best = 0.0
    for _, label in items:
        if label:
            tp += 1
        else:
            fp += 1
        if tp:
            best = max(best, 2 * tp / (2 * tp + fp + (positives - tp)))
    return best


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__)
    out, seq, method, poses_path = argv[1:]
    yaw = []
    for line in open(poses_path):
        v = [float(x) for x in line.split()]
        if len(v) != 12:
            sys.exit(f"{poses_path}: a line without 12 numbers")
        yaw.append(math.atan2(v[10], v[2]))
    pairs = [line.split() for line in open(f"{out}/pairs/{seq}.txt")]
    scores = [line.split() for line in open(f"{out}/scores/none/{method}/{seq}.txt")]
    if len(pairs) != len(scores):
        sys.exit(f"{out}: {len(pairs)} pairs but {len(scores)} scores")
    every, same, reverse = [], [], []
    for (i, j, label), (score, label2) in zip(pairs, scores):
        if label != label2:
            sys.exit(f"{out}: pair {i} {j} labelled {label} in the pairs, {label2} in the scores")
        item = (float(score), int(label))
        every.append(item)
        if not item[1]:
            same.append(item)
            reverse.append(item)
            continue
        d = abs((yaw[int(i)] - yaw[int(j)] + math.pi) % (2 * math.pi) - math.pi)
        (same if d < math.pi / 2 else reverse).append(item)
    n_same = sum(label for _, label in same)
    n_reverse = sum(label for _, label in reverse)
    print(f"{seq} {method}: F1max all {f1max(every, n_same + n_reverse):.3f} ({n_same + n_reverse} positives), "
          f"same direction {f1max(same, n_same):.3f} ({n_same}), reverse {f1max(reverse, n_reverse):.3f} ({n_reverse})")


if __name__ == "__main__":
    main(sys.argv)
