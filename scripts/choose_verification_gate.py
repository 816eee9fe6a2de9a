#!/usr/bin/env python3
"""Choose the speed defaults of loop verification from acceptance-off validation runs (rule:
docs/experiments.md, 2026-12-22): the registration algorithm, the descriptor gate and the
coarse-stage bound.

Input: `dsc loop --registrations-out` CSVs of VALIDATION drives run with `--min-fitness 2
--threshold inf` (every candidate of every frame registered and logged, with its descriptor
distance and coarse fitness), one with GICP and one with point-to-plane, and the acceptance
thresholds of each (RegistrationConfig's for GICP; choose_verification_thresholds.py's for
point-to-plane).

  1. Algorithm: point-to-plane replaces GICP only if, replayed with its thresholds, it accepts
     >= 99 % as many frames with a true loop as GICP, with zero false ones, at less CPU a
     registration (given on the command line, from the runs' logs).
  2. Gate: on the chosen run, the smallest distance (rounded up to 0.01) with which the cascade
     (a frame's candidates within the gate, in order, the first accepted one is the loop) keeps
     >= 99 % of the frames verified correctly without a gate.
  3. Coarse bound: the lowest coarse fitness of any registration accepted on the chosen run,
     rounded down to 0.05, minus 0.05.

  scripts/choose_verification_gate.py GICP.csv GICP_MS P2P.csv P2P_MS F R C [F R C]
    (F R C: min_fitness, max_rmse, min_constraint of GICP, then of point-to-plane; the latter
    default to GICP's)
"""
import csv
import math
import sys

from choose_verification_thresholds import accepted as passes
from choose_verification_thresholds import candidate


def load(path):
    frames = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["true_distance_m"] == "":
                continue
            frames.setdefault(r["query_frame"], []).append(candidate(r))
    return frames


def accepted(x, th):
    return passes(x, *th)


def replay(frames, th, gate=math.inf, coarse=0.0):
    """Frames verified with a true / a false loop, and the accepted loops."""
    true_acc = false_acc = 0
    loops = []
    for cands in frames.values():
        for x in cands:
            if x["dist"] > gate:
                break  # ranked by distance: the rest are farther
            if x["coarse"] < coarse:
                continue
            if accepted(x, th):
                loops.append(x)
                if x["tdist"] < 3.0:
                    true_acc += 1
                else:
                    false_acc += 1
                break
    return true_acc, false_acc, loops


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def main():
    if len(sys.argv) not in (8, 11):
        print(__doc__)
        return 2
    g_path, g_ms, p_path, p_ms = sys.argv[1], float(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    g_th = tuple(float(v) for v in sys.argv[5:8])
    p_th = tuple(float(v) for v in sys.argv[8:11]) if len(sys.argv) == 11 else g_th
    runs = {"gicp": (load(g_path), g_th, g_ms), "point-to-plane": (load(p_path), p_th, p_ms)}
    for name, (frames, th, ms) in runs.items():
        t, f, loops = replay(frames, th)
        regs = sum(len(c) for c in frames.values())
        print(f"{name}: {len(frames)} frames, {regs} registrations, {ms} ms CPU each; thresholds {th}: "
              f"{t} true / {f} false; median pose error {median([x['err'] for x in loops]):.4f} m "
              f"{median([x['err_deg'] for x in loops]):.3f} deg")
    gt, _, _ = replay(runs["gicp"][0], g_th)
    pt, pf, _ = replay(runs["point-to-plane"][0], p_th)
    chosen = "point-to-plane" if pt >= 0.99 * gt and pf == 0 and p_ms < g_ms else "gicp"
    print(f"1. algorithm: {chosen} (point-to-plane {pt} true / {pf} false against GICP {gt}: "
          f"needs >= {0.99 * gt:.2f}, zero false, less CPU)")
    frames, th, _ = runs[chosen]
    base, _, _ = replay(frames, th)
    dists = sorted({round(x["dist"], 6) for c in frames.values() for x in c})
    gate = None
    for d in dists:
        g = math.ceil(d * 100 - 1e-9) / 100
        t, f, _ = replay(frames, th, g)
        if t >= 0.99 * base:
            gate = g
            break
    t, f, _ = replay(frames, th, gate)
    regs = sum(sum(1 for x in c if x["dist"] <= gate) for c in frames.values())
    reg_frames = sum(any(x["dist"] <= gate for x in c) for c in frames.values())
    print(f"2. gate: {gate:.2f} ({t} true / {f} false of {base} without a gate, >= {0.99 * base:.2f} needed; "
          f"{reg_frames} frames / {regs} registrations within it)")
    low = min(x["coarse"] for c in frames.values() for x in c if accepted(x, th))
    bound = round(math.floor(low * 20 + 1e-9) / 20 - 0.05, 2)
    t2, f2, _ = replay(frames, th, gate, bound)
    within = [x for c in frames.values() for x in c if x["dist"] <= gate]
    rejected = sum(x["coarse"] < bound for x in within)
    print(f"3. coarse bound: {bound:.2f} (lowest coarse fitness of an accepted registration {low:.4f}); "
          f"with gate and bound {t2} true / {f2} false; {rejected} of the {len(within)} registrations within "
          f"the gate end after the coarse stage")
    return 0


if __name__ == "__main__":
    sys.exit(main())
