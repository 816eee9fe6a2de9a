#!/bin/bash
# One test sequence in other simulated worlds: the same trajectory and SSC pair list, only the
# world seed changed (`dsc eval --sim SEQ --sim-seed W`), every frame, each model with
# `dsc-yaw12` and Scan Context once. Prints F1max per world and model and the mean over the
# worlds. A diagnosis of how much of a test score is the world's draw (docs/experiments.md, "06 in
# other worlds"); it simulates a test trajectory, so it must not choose models.
#
#   tools/experiments/other_worlds.sh SEQ OUT MODEL... [-- WORLDS]     (WORLDS default: 0 9 10 11 12)
#   tools/experiments/other_worlds.sh 06 out/worlds06 models/dsc-default.dscm out/train-AA/best.dscm
#
# OUT/<model#>-<W> holds one `dsc eval` run each, OUT/cache-<W> the descriptor caches (the
# key names the model). About 40 s a model and world for 06 on 2 threads.
set -euo pipefail
if [ $# -lt 3 ]; then
  sed -n 2,12p "$0" >&2
  exit 2
fi
seq=$1
out=$2
shift 2
models=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  models+=("$1")
  shift
done
[ $# -gt 0 ] && shift
worlds=("$@")
[ ${#worlds[@]} -gt 0 ] || worlds=(0 9 10 11 12)
[ ${#models[@]} -gt 0 ] || { echo "other_worlds: no MODEL given" >&2; exit 2; }
root=$(cd "$(dirname "$0")/../.." && pwd)
dsc=${DSC:-$root/build/apps/dsc/dsc}
[ -x "$dsc" ] || { echo "other_worlds: no dsc binary at $dsc (make build, or set DSC)" >&2; exit 1; }
for m in "${models[@]}"; do [ -f "$m" ] || { echo "other_worlds: no model file $m" >&2; exit 1; }; done
mkdir -p "$out"
for w in "${worlds[@]}"; do
  for k in "${!models[@]}"; do
    methods=dsc-yaw12
    [ "$k" = 0 ] && methods=dsc-yaw12,sc
    "$dsc" eval --sim "$seq" --sim-seed "$w" --methods "$methods" --model "${models[$k]}" --no-plots --threads 2 \
      --cache "$out/cache-$w" --out "$out/$k-$w" >"$out/$k-$w.log" 2>&1 ||
      { echo "other_worlds: dsc eval failed, see $out/$k-$w.log" >&2; exit 1; }
  done
done
PYTHONPATH="$root/tools/experiments" python3 - "$out" "$seq" "${#models[@]}" "${worlds[@]}" -- "${models[@]}" <<'EOF'
import sys
from eval_run import read_f1max_table
args = sys.argv[1:]
cut = args.index("--")
out, seq, n = args[0], args[1], int(args[2])
worlds, models = args[3:cut], args[cut + 1:]


def f1(run, method):
    table = read_f1max_table(f"{out}/{run}")
    if seq not in table.get(method, {}):
        sys.exit(f"other_worlds: no {method} {seq} in {out}/{run}/tables.md")
    return table[method][seq][0]


cols = [(f"{k}-", "dsc-yaw12", models[k]) for k in range(n)] + [("0-", "sc", "sc")]
print(f"{seq}, F1max over every frame (dsc-yaw12; sc)")
print("| world | " + " | ".join(name for _, _, name in cols) + " |")
print("|---" * (len(cols) + 1) + "|")
sums = [0.0] * len(cols)
for w in worlds:
    row = [f1(prefix + w, method) for prefix, method, _ in cols]
    sums = [a + b for a, b in zip(sums, row)]
    print(f"| {w} | " + " | ".join(f"{x:.3f}" for x in row) + " |")
print(f"| mean of {len(worlds)} | " + " | ".join(f"{x / len(worlds):.4f}" for x in sums) + " |")
EOF
