#!/usr/bin/env python3
"""Markdown table of tools/experiments/loop_table.sh OUT: per sequence the frames streamed, frames
with candidates verified, verified loops, wrong loops (relative pose more than 0.5 m / 2 degrees
off the truth in the ground plane), recall (correct loops / frames with a frame < 3 m away and
>= 30 s older), pose error of the loops (median, 95th percentile, from registrations_NN.csv), ATE
before / after the pose graph where one was run, verification CPU per candidate and per frame,
frames per second. Totals pool every sequence.

  tools/experiments/loop_table.py OUT
"""
import csv
import glob
import os
import re
import sys


def num(pattern, text, cast=float):
    m = re.search(pattern, text)
    return tuple(cast(g) for g in m.groups()) if m else None


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))] if v else float("nan")


def main():
    out = sys.argv[1]
    rows, all_t, all_r, all_per = [], [], [], []
    tot = dict(frames=0, proposed=0, loops=0, wrong=0, revisits=0, correct=0, cands=0, cpu_s=0.0, secs=0.0)
    for log in sorted(glob.glob(os.path.join(out, "log_*.txt"))):
        s = os.path.basename(log)[4:-4]
        text = open(log).read()
        done = num(r"(\d+) frames in ([\d.]+) s \(([\d.]+) frames/s\), (\d+) loop", text)
        if not done:
            continue  # a run still going (or stopped)
        frames, secs, fps, _ = done
        proposed, cands, _, cpu = num(r"verification: (\d+) frames had candidates verified, (\d+) candidates"
                                      r"(?: \(\+\d+ run ahead and not needed\))?, "
                                      r"([\d.]+) ms each \(wall\), ([\d.]+) ms CPU", text)
        (revisits,) = num(r"recall is over the\s+(\d+) frames", text, int)
        loops, correct, wrong, recall = num(r"verified loops: (\d+), (\d+) correct, (\d+) wrong; recall ([\d.]+)", text)
        ate = num(r"([\d.]+) m before, ([\d.]+) m after \(([\d.]+)x\)", text)
        with open(os.path.join(out, f"registrations_{s}.csv")) as f:
            accepted = [r for r in csv.DictReader(f) if r["accepted"] == "1" and r["error_m"] != ""]
        et = [float(r["error_m"]) for r in accepted]
        er = [float(r["error_deg"]) for r in accepted]
        all_t += et
        all_r += er
        # The median of the per-frame verification CPU, where the run wrote its frames CSV.
        median = None
        frames_csv = os.path.join(out, f"frames_{s}.csv")
        if os.path.exists(frames_csv):
            with open(frames_csv) as f:
                per = [float(r["verify_cpu_ms"]) for r in csv.DictReader(f)]
            all_per.extend(per)
            median = pct(per, .5)
        rows.append((s, int(frames), int(proposed), int(loops), int(wrong), recall, et, er, ate, cpu,
                     cpu * cands / frames, median, fps))
        for k, v in (("frames", frames), ("proposed", proposed), ("loops", loops), ("wrong", wrong),
                     ("revisits", revisits), ("correct", round(recall * revisits)), ("cands", cands),
                     ("cpu_s", cands * cpu / 1e3), ("secs", secs)):
            tot[k] += v
    print("| seq | frames | verified frames | loops | wrong | recall | error median (m / deg) | error p95 (m / deg) "
          "| ATE before -> after (m) | ms CPU a candidate, a frame (mean, median) | frames/s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for s, frames, proposed, loops, wrong, recall, et, er, ate, cpu, per_frame, median, fps in rows:
        a = f"{ate[0]:.2f} -> {ate[1]:.3f} ({ate[2]:.1f}x)" if ate else "-"
        m = f"{median:.1f}" if median is not None else "-"
        print(f"| {s} | {frames} | {proposed} | {loops} | {wrong} | {recall:.3f} | {pct(et, .5):.3f} / {pct(er, .5):.2f} "
              f"| {pct(et, .95):.3f} / {pct(er, .95):.2f} | {a} | {cpu:.1f}, {per_frame:.1f}, {m} | {fps:.1f} |")
    rec = tot["correct"] / max(1, tot["revisits"])
    print(f"| all | {tot['frames']:.0f} | {tot['proposed']:.0f} | {tot['loops']:.0f} | {tot['wrong']:.0f} | {rec:.3f} | "
          f"{pct(all_t, .5):.3f} / {pct(all_r, .5):.2f} | {pct(all_t, .95):.3f} / {pct(all_r, .95):.2f} | | "
          f"{1e3 * tot['cpu_s'] / max(1, tot['cands']):.1f}, {1e3 * tot['cpu_s'] / max(1, tot['frames']):.1f}, "
          f"{pct(all_per, .5) if all_per else float('nan'):.1f} | "
          f"{tot['frames'] / max(tot['secs'], 1e-9):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
