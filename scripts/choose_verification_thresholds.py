#!/usr/bin/env python3
"""Choose the acceptance thresholds of loop verification from validation runs.

Input: one or more CSVs written by `dsc loop --registrations-out FILE` on VALIDATION drives with
acceptance switched off (`--min-fitness 2`: nothing is accepted, so every one of the
--verify-candidates candidates of every frame is registered and logged). The script replays the
cascade of `dsc loop` (a frame's candidates in order, the first that passes is the loop) for every
setting of a grid, and applies the rule written down before any test sequence was run
(docs/experiments.md, 2026-12-16):

  1. max_translation is fixed at 2.75 m (the 3 m ground-truth rule of the task, less a margin for
     registration error); a registration whose estimated translation is farther is rejected.
  2. Over the grid min_fitness 0.30..0.95 (0.05), max_rmse 0.25..0.60 (0.05), min_constraint
     {0, 0.01, 0.02, 0.03, 0.05}: keep the settings with ZERO accepted false loops (true distance
     >= 3 m); among them take the one accepting the most frames with a true loop; ties go to the
     stricter setting (higher fitness, lower rmse, higher constraint).
  3. Margin: min_fitness + 0.05 (a false loop on the test drives should need a better fit than
     the best false one seen here).

  scripts/choose_verification_thresholds.py RUN.csv [RUN2.csv ...]
"""
import csv
import itertools
import sys

MAX_T = 2.75


def candidate(r):
    """One row of `dsc loop --registrations-out` (with ground truth) as the replays read it; the
    descriptor distance, rotation error and coarse fitness where the row has them."""
    x = dict(fit=float(r["fitness"]), rmse=float(r["rmse"]), con=float(r["constraint"]),
             tdist=float(r["true_distance_m"]), est_t=float(r.get("offset_m", r.get("revisit_offset_m", r.get("est_translation_m")))),
             err=float(r["error_m"]))
    for key, column in (("dist", "distance"), ("err_deg", "error_deg"), ("coarse", "coarse_fitness")):
        if r.get(column, "") != "":
            x[key] = float(r[column])
    return x


def accepted(x, f, r, c):
    """dsc loop's acceptance: fitness, RMSE, constraint and the revisit offset."""
    return x["fit"] >= f and x["rmse"] <= r and x["con"] >= c and x["est_t"] <= MAX_T


def load(paths):
    frames = {}  # (file, query) -> list of candidate dicts in order
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                if r["true_distance_m"] == "":
                    continue
                frames.setdefault((p, r["query_frame"]), []).append(candidate(r))
    return frames


def replay(frames, f, r, c):
    true_acc = false_acc = 0
    for cands in frames.values():
        for x in cands:
            if accepted(x, f, r, c):
                if x["tdist"] < 3.0:
                    true_acc += 1
                else:
                    false_acc += 1
                break
    return true_acc, false_acc


def main():
    frames = load(sys.argv[1:])
    with_true = sum(any(x["tdist"] < 3.0 for x in c) for c in frames.values())
    print(f"{len(frames)} frames registered, {with_true} with a true candidate among theirs")
    best = None
    fits = [round(0.30 + 0.05 * i, 2) for i in range(14)]
    rmses = [round(0.25 + 0.05 * i, 2) for i in range(8)]
    cons = [0.0, 0.01, 0.02, 0.03, 0.05]
    for f, r, c in itertools.product(fits, rmses, cons):
        t, fa = replay(frames, f, r, c)
        if fa:
            continue
        key = (t, f, -r, c)
        if best is None or key > best[0]:
            best = (key, f, r, c, t)
    if best is None:
        print("no setting of the grid accepts zero false loops")
        return 1
    _, f, r, c, t = best
    print(f"best zero-false setting: min_fitness {f}, max_rmse {r}, min_constraint {c}: {t} frames accepted")
    f2 = round(f + 0.05, 2)
    t2, fa2 = replay(frames, f2, r, c)
    print(f"chosen (fitness + 0.05 margin): min_fitness {f2}, max_rmse {r}, min_constraint {c}, "
          f"max_translation {MAX_T}: {t2} true / {fa2} false accepted on validation "
          f"(recall of registered frames with a true candidate {t2 / max(1, with_true):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
