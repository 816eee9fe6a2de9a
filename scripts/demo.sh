#!/usr/bin/env bash
# The demo (`make demo`): the whole job on data the repository carries (data/demo: a procedural
# 589-frame loop drive with a revisit after 44 s), no ../shared needed:
#   simulate along the drive -> describe with DSC and the baselines -> pairs -> F1max/EP table,
#   PR curves and loop maps (PNG) -> online loop closure with the database (dsc loop).
# Output goes to out/demo/. A few minutes on 2 cores.
set -euo pipefail
BUILD=${1:-build}
DSC="$BUILD/bin/dsc"
OUT=out/demo
mkdir -p "$OUT"

MODEL_ARGS=()
if [ -f models/dsc-default.dscm ]; then
  MODEL_ARGS=(--model models/dsc-default.dscm)
else
  echo "demo: models/dsc-default.dscm not found: DSC runs UNTRAINED (random weights, seed 1)" >&2
  MODEL_ARGS=(--random-init 1)
fi

echo "== 1. Evaluation on the simulated demo drive (DSC vs Scan Context, ISC, M2DP) =="
"$DSC" eval --sim demo --sim-root data --methods dsc,sc,isc,m2dp "${MODEL_ARGS[@]}" \
  --pairs generated --rotate --occlude --out "$OUT/eval"

echo
# The defaults: the best 3 candidates of every frame are verified (an initial pose search, ICP,
# acceptance on the registration's evidence; docs/loop_closure.md).
echo "== 2. Online loop closure (dsc loop, DSC descriptors in the exact database) =="
"$DSC" loop --sim demo --sim-root data --method dsc "${MODEL_ARGS[@]}" \
  --out "$OUT/loops.csv" --save-db "$OUT/demo.dscdb"
echo "loop closures: $OUT/loops.csv ($(($(wc -l < "$OUT/loops.csv") - 1)) lines)"

echo
echo "demo outputs:"
echo "  tables   $OUT/eval/tables.md, $OUT/eval/results.csv"
echo "  plots    $(ls "$OUT"/eval/plots/*.png | tr '\n' ' ')"
echo "  loops    $OUT/loops.csv, map database $OUT/demo.dscdb"
