#!/usr/bin/env python3
"""Markdown table of tools/experiments/loop_table.sh OUT: per sequence the frames streamed,
frames with candidates registered (proposed), verified loops, false accepted (match >= 3 m away),
recall (verified correct / frames with a true match >= 30 s older), relative pose error of the
verified loops (median, 95th percentile), ATE before / after the pose graph where one was run,
ATE's horizontal / vertical parts and the ATE of the same loops at their true poses where the log
has them, registration time (wall clock, and CPU time of the one verifying thread where the log has it)
and frames per second. Totals pool the loops of every sequence.

Sequences run with acceptance off (off_log_NN.txt, off_registrations_NN.csv: `--min-fitness 2`,
every candidate of every frame registered and logged) are replayed with the default thresholds
of RegistrationConfig (given below as DEFAULTS) in the order `dsc loop` tries them, which gives
the same loops as a run with the defaults; their time is that of registering all candidates.

  tools/experiments/loop_table.py OUT
"""
import csv
import glob
import os
import re
import statistics
import sys


def num(pattern, text, cast=float):
    m = re.search(pattern, text)
    return tuple(cast(g) for g in m.groups()) if m else None


# RegistrationConfig's acceptance defaults: min_fitness, max_rmse, min_constraint, max_translation.
DEFAULTS = (0.85, 0.55, 0.02, 2.75)


def replay(path):
    """The loops a run with DEFAULTS accepts, from an acceptance-off registrations log."""
    f, r, c, t = DEFAULTS
    first = {}
    with open(path) as fh:
        for row in csv.DictReader(fh):
            q = row["query_frame"]
            if q in first:
                continue
            if (float(row["fitness"]) >= f and float(row["rmse"]) <= r and float(row["constraint"]) >= c
                    and float(row.get("revisit_offset_m", row.get("est_translation_m"))) <= t):
                first[q] = row
    return list(first.values())


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))] if v else float("nan")


def main():
    out = sys.argv[1]
    rows, all_t, all_r = [], [], []
    tot = dict(frames=0, proposed=0, verified=0, false=0, revisits=0, correct=0, regs=0, reg_s=0.0, secs=0.0)
    logs = sorted(glob.glob(os.path.join(out, "log_*.txt")) + glob.glob(os.path.join(out, "off_log_*.txt")),
                  key=lambda p: os.path.basename(p).split("_")[-1])
    for log in logs:
        off = os.path.basename(log).startswith("off_")
        s = os.path.basename(log).split("_")[-1][:-4]
        text = open(log).read()
        frames, secs, fps, loops = num(r"(\d+) frames in ([\d.]+) s \(([\d.]+) frames/s\), (\d+) loop", text)
        proposed, regs, ms = num(r"verification: (\d+) frames had candidates registered, (\d+) registrations, ([\d.]+) ms",
                                 text)
        (revisits,) = num(r"recall is over the\s+(\d+) frames", text, int)
        reported, precision, recall = num(r"at the threshold: (\d+) reported, precision ([\d.]+), recall ([\d.]+)", text)
        ate = num(r"([\d.]+) m before, ([\d.]+) m after \(([\d.]+)x\)", text)
        hv = num(r"horizontal ([\d.]+) -> ([\d.]+) m, vertical ([\d.]+) -> ([\d.]+) m", text)
        bound = num(r"true relative poses: ([\d.]+) m", text)
        if ate and hv:
            ate = ate + hv + (bound or (float("nan"),))
        cpu = num(r"([\d.]+) ms CPU", text)
        cpu = cpu[0] if cpu else None
        if off:
            accepted = replay(os.path.join(out, f"off_registrations_{s}.csv"))
            loops = len(accepted)
            false = sum(float(r["true_distance_m"]) >= 3.0 for r in accepted)
            correct = loops - false
            recall = correct / max(1, revisits)
        else:
            (false,) = num(r"verified loops: (\d+) false accepted", text, int)
            correct = round(recall * revisits)
            with open(os.path.join(out, f"registrations_{s}.csv")) as f:
                accepted = [r for r in csv.DictReader(f) if r["accepted"] == "1"]
        # Pose errors of the verified loops.
        et = [float(r["error_m"]) for r in accepted if r["error_m"] != ""]
        er = [float(r["error_deg"]) for r in accepted if r["error_deg"] != ""]
        all_t += et
        all_r += er
        rows.append((s, int(frames), int(proposed), int(loops), false, recall, et, er, ate, ms, cpu, fps))
        for k, v in (("frames", frames), ("proposed", proposed), ("verified", loops), ("false", false),
                     ("revisits", revisits), ("correct", correct), ("regs", regs), ("reg_s", regs * ms / 1e3),
                     ("secs", secs), ("cpu_s", regs * (cpu or 0) / 1e3)):
            tot[k] = tot.get(k, 0) + v
    print("| seq | frames | proposed | verified | false | recall | error median (m / deg) | error p95 (m / deg) "
          "| ATE before -> after (m) | ms / registration wall, CPU | frames/s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for s, frames, proposed, loops, false, recall, et, er, ate, ms, cpu, fps in rows:
        a = f"{ate[0]:.2f} -> {ate[1]:.3f} ({ate[2]:.1f}x)" if ate else "-"
        if ate and len(ate) == 8:
            a += f"; horizontal {ate[3]:.2f} -> {ate[4]:.2f}, vertical {ate[5]:.2f} -> {ate[6]:.2f}; true loops {ate[7]:.3f}"
        c = f"{cpu:.1f}" if cpu is not None else "-"
        print(f"| {s} | {frames} | {proposed} | {loops} | {false} | {recall:.3f} | "
              f"{pct(et, .5):.3f} / {pct(er, .5):.2f} | {pct(et, .95):.3f} / {pct(er, .95):.2f} | {a} | {ms:.1f}, {c} | "
              f"{fps:.1f} |")
    rec = tot["correct"] / max(1, tot["revisits"])
    print(f"| all | {tot['frames']:.0f} | {tot['proposed']:.0f} | {tot['verified']:.0f} | {tot['false']} | {rec:.3f} | "
          f"{pct(all_t, .5):.3f} / {pct(all_r, .5):.2f} | {pct(all_t, .95):.3f} / {pct(all_r, .95):.2f} | | "
          f"{1e3 * tot['reg_s'] / max(1, tot['regs']):.1f}, {1e3 * tot['cpu_s'] / max(1, tot['regs']):.1f} | "
          f"{tot['frames'] / max(tot['secs'], 1e-9):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
