#!/bin/bash
# The six validation drives of docs/experiments.md ("Validation sets"), none used by any training, the
# trainer's validation or the test, scored at stride 2:
#   city11..13  procedural city drives (`dsc simulate --make-city-trajectory --trajectory-seed 11/12/13`),
#               each in a randomized world (`--world-profile random --sim-seed 21/22/23`);
#               revisits half the same way, half reversed;
#   loopA..C    two laps the same way of a 420 x 160, 300 x 220, 520 x 110 m rectangle
#               (tools/experiments/make_loop_drive.py), in the default world (`--world-profile none
#               --sim-seed 31/32/33`); every revisit in the same direction.
# Prints F1max / EP per drive and method, and the mean F1max per set and over all six.
#
#   tools/experiments/validation_drives.sh MODEL OUT [METHODS]     (METHODS default dsc,dsc-yaw12,sc)
#
# EVAL_ARGS adds options to every `dsc eval` (e.g. "--sensor vlp16", or "--rotate", whose
# F1max per drive eval_run.read_robustness_table reads; validation_conditions.py sums them up).
#
# OUT/trajectories holds the drives (written once), OUT/<drive> one `dsc eval` run each,
# OUT/cache-<drive> their descriptor caches (shared across models: the key names the model).
# About 3 min for all six with the default methods on 2 threads.
set -euo pipefail
if [ $# -lt 2 ] || [ $# -gt 3 ]; then
  sed -n 2,18p "$0" >&2
  exit 2
fi
model=$1
out=$2
methods=${3:-dsc,dsc-yaw12,sc}
root=$(cd "$(dirname "$0")/../.." && pwd)
dsc=${DSC:-$root/build/apps/dsc/dsc}
[ -x "$dsc" ] || { echo "validation_drives: no dsc binary at $dsc (make build, or set DSC)" >&2; exit 1; }
[ -f "$model" ] || { echo "validation_drives: no model file $model" >&2; exit 1; }
trajectories=$out/trajectories
mkdir -p "$trajectories"
for s in 11 12 13; do
  [ -f "$trajectories/city$s/poses.txt" ] ||
    "$dsc" simulate --make-city-trajectory --trajectory-seed "$s" --out "$trajectories/city$s" >/dev/null
done
loop() {  # name width height
  [ -f "$trajectories/$1/poses.txt" ] || python3 "$root/tools/experiments/make_loop_drive.py" "$trajectories/$1" "$2" "$3" >/dev/null
}
loop loopA 420 160
loop loopB 300 220
loop loopC 520 110
run() {  # drive world-profile sim-seed
  "$dsc" eval --sim "$1" --sim-root "$trajectories" --world-profile "$2" --sim-seed "$3" \
    --methods "$methods" --stride 2 --model "$model" --threads 2 --no-plots \
    --cache "$out/cache-$1" --out "$out/$1" ${EVAL_ARGS:-} >"$out/$1.log" 2>&1 ||
    { echo "validation_drives: dsc eval failed on $1, see $out/$1.log" >&2; exit 1; }
}
run city11 random 21
run city12 random 22
run city13 random 23
run loopA none 31
run loopB none 32
run loopC none 33
PYTHONPATH="$root/tools/experiments" python3 - "$out" "$methods" <<'EOF'
import sys
from eval_run import read_f1max_table
out, methods = sys.argv[1], sys.argv[2].split(",")
drives = ["city11", "city12", "city13", "loopA", "loopB", "loopC"]
tables = {d: read_f1max_table(f"{out}/{d}") for d in drives}
print("| method | " + " | ".join(drives) + " | city mean | loop mean | mean F1max |")
print("|---" * (len(drives) + 4) + "|")
for m in methods:
    missing = [d for d in drives if d not in tables[d].get(m, {})]
    if missing:
        sys.exit(f"validation_drives: no {m} row for {', '.join(missing)} in {out}/*/tables.md")
    r = [tables[d][m][d] for d in drives]
    f1 = [f for f, _ in r]
    cells = " | ".join(f"{f:.3f}/{e:.3f}" for f, e in r)
    print(f"| {m} | {cells} | {sum(f1[:3]) / 3:.4f} | {sum(f1[3:]) / 3:.4f} | {sum(f1) / 6:.4f} |")
EOF
