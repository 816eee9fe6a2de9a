#!/bin/sh
# The verified-loop table of docs/loop_closure.md: `dsc loop` with its default settings on the
# six simulated test sequences (every STRIDE-th frame), drifting odometry (seed 1) and the pose
# graph on 00, 05 and 08, one PNG plot each; then tools/experiments/loop_table.py OUT prints the
# table. Run only after the defaults were chosen on validation (docs/experiments.md).
#   tools/experiments/loop_table.sh BUILD OUT [STRIDE=4] [SEQUENCES="00 02 05 06 07 08"]
# DSC=binary overrides BUILD/apps/dsc/dsc; LOOP_ARGS adds options to every run.
set -eu
BUILD=$1
OUT=$2
STRIDE=${3:-4}
SEQS=${4:-"00 02 05 06 07 08"}
DSC=${DSC:-$BUILD/apps/dsc/dsc}
LOOP_ARGS=${LOOP_ARGS:-}
mkdir -p "$OUT"
for s in $SEQS; do
  extra=""
  case $s in 00|05|08) extra="--simulate-drift 1 --optimize --plot $OUT/loop_closure_$s.png" ;; esac
  echo "== $s (stride $STRIDE) $(date -u +%H:%M:%S)"
  # shellcheck disable=SC2086
  nice -n 19 "$DSC" loop --sim "$s" --stride "$STRIDE" --out "$OUT/loops_$s.csv" \
    --registrations-out "$OUT/registrations_$s.csv" --frames-out "$OUT/frames_$s.csv" $LOOP_ARGS $extra \
    2>"$OUT/log_$s.txt"
  grep -E "frames in|verification:|verified loops|trajectory error" "$OUT/log_$s.txt" || true
done
