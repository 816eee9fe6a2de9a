#!/usr/bin/env python3
"""The verification rule of docs/experiments.md ("Loops on real scans"), on validation runs of
`dsc loop ... --min-search-score 0 --registrations-out R.csv`:

  1. min_search_score = the lowest search score of any correct accepted registration (pose error
     <= 0.5 m in the ground plane and <= 2 degrees), rounded down to 0.05, minus 0.05;
  2. min_fitness: 0.85 if no wrong registration (pose error above that) is accepted, else raised
     in steps of 0.01 until none is.

    scripts/choose_search_score.py R1.csv [R2.csv ...]
"""
import csv
import math
import sys


def rows(paths):
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                if r["error_m"] == "":
                    continue
                yield {k: float(r[k]) for k in ("search_score", "fitness", "rmse", "constraint", "accepted",
                                                "error_m", "error_deg", "offset_m")}


def main(paths):
    regs = list(rows(paths))
    correct = [r for r in regs if r["error_m"] <= 0.5 and r["error_deg"] <= 2.0]
    accepted_ok = [r for r in correct if r["accepted"]]
    wrong = [r for r in regs if r["accepted"] and not (r["error_m"] <= 0.5 and r["error_deg"] <= 2.0)]
    low = min(r["search_score"] for r in accepted_ok)
    score = math.floor(low / 0.05 + 1e-9) * 0.05 - 0.05
    fitness = 0.85
    while any(r["fitness"] >= fitness for r in wrong):
        fitness = round(fitness + 0.01, 2)
    kept = [r for r in accepted_ok if r["search_score"] >= score and r["fitness"] >= fitness]
    below = [r for r in regs if r["search_score"] < score]
    print(f"{len(regs)} registrations with ground truth; {len(accepted_ok)} correct accepted, {len(wrong)} wrong "
          f"accepted (fitness of the wrong ones: {sorted(round(r['fitness'], 3) for r in wrong)})")
    print(f"lowest search score of a correct accepted registration {low:.4f} -> min_search_score {score:.2f}; "
          f"min_fitness {fitness:.2f}")
    print(f"with them: {len(kept)} correct accepted kept; {len(below)} of {len(regs)} registrations end at the "
          f"search (no ICP)")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
