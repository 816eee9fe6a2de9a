#!/usr/bin/env bash
# Short ablations of the settings the paper leaves open (docs/experiments.md, "Network options"): each run
# trains on simulated KITTI 09 + its revisit pass for 2 x 256 tuples and reports the protocol
# validation F1max on 09 in world seed 2. Usage: tools/experiments/ablations.sh [BUILD] [OUT]
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/ablations-revisit}
DSC="$BUILD/apps/dsc/dsc"
mkdir -p "$OUT"
base=(--train 09 --revisit-passes 1 --positive-min-time 30 --val 09 --val-seed 2 --epochs 2
      --tuples-per-epoch 256 --batch 4 --lr 2e-3 --final-lr 0.05 --yaw-prob 0 --occlusion-prob 0
      --mining-pool 384 --train-seed 1 --threads "${THREADS:-1}" --cache cache/features
      # the paper's network and the library's tuple defaults (dsc train's defaults are the shipped recipe)
      --sim-seed 1 --randomized-seed '' --positive closest --near-negatives 0 --near-negative-max 50
      --layout 0x0 --layout-width 16 --max-height-unit 0 --yaw-max 180 --time-budget 0)
run() {  # name, extra options...
  local name=$1; shift
  rm -rf "${OUT:?}/$name"
  "$DSC" train "${base[@]}" "$@" --out "$OUT/$name" > "$OUT/$name.log" 2>&1
  echo "$name: $(tail -n +2 "$OUT/$name/train_log.csv" | cut -d, -f5 | paste -sd' ')"
}
if [[ $# -gt 2 ]]; then  # only the named runs: tools/experiments/ablations.sh BUILD OUT name...
  shift 2
  for n in "$@"; do
    case $n in
      base) run base ;; eigen-raw) run eigen-raw --eigen raw ;; eigen-ratios) run eigen-ratios --eigen ratios ;;
      k8) run k8 --k 8 ;; k20) run k20 --k 20 ;; clusters8) run clusters8 --clusters 8 ;;
      clusters32) run clusters32 --clusters 32 ;; no-eigen) run no-eigen --ablate no-eigen ;;
      polar) run polar --edge-frame polar ;; *) echo "unknown run $n" >&2; exit 2 ;;
    esac
  done
  exit 0
fi
run base
run eigen-raw --eigen raw
run eigen-ratios --eigen ratios
run k8 --k 8
run k20 --k 20
run clusters8 --clusters 8
run clusters32 --clusters 32
run no-eigen --ablate no-eigen
run polar --edge-frame polar
