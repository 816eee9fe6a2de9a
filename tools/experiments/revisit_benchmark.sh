#!/bin/sh
# The revisit benchmark of docs/loop_closure.md: `dsc loop` with its defaults on revisit drives
# (a drive, then a second pass along it in the same world: up to LATERAL m to the side, +-30 deg
# of yaw jitter, a quarter of its stretches reversed, every parked car redrawn, roads 12 m to the
# kerb) of the first 1100 frames of each sequence, every STRIDE-th frame; then the cross-sensor
# case (the second pass by a VLP-16 or an OS1-64, the first by the HDL-64E, 2.5 m to the side).
# Prints the table of tools/experiments/revisit_benchmark.py.
#   tools/experiments/revisit_benchmark.sh BUILD OUT [STRIDE=4] [SEQUENCES="00 02 05 06 07 08"] [LATERAL=10]
set -eu
BUILD=$1
OUT=$2
STRIDE=${3:-4}
SEQS=${4:-"00 02 05 06 07 08"}
LATERAL=${5:-10}
DSC=${DSC:-$BUILD/apps/dsc/dsc}
SIM_ARGS=${SIM_ARGS:-}
mkdir -p "$OUT"
drive="--sim-frames 0:1100 --revisit-yaw 30 --revisit-reverse 0.25 --road-half-width 12"
tables=""
for s in $SEQS; do
  echo "== $s (stride $STRIDE, lateral $LATERAL m)"
  # shellcheck disable=SC2086
  nice -n 19 "$DSC" loop --sim "$s" $SIM_ARGS $drive --revisit-lateral "$LATERAL" --stride "$STRIDE" \
    --out "$OUT/loops_$s.csv" --frames-out "$OUT/frames_$s.csv" --registrations-out "$OUT/registrations_$s.csv" \
    2>"$OUT/log_$s.txt"
  grep -E "frames in|verification:|verified loops" "$OUT/log_$s.txt" || true
  tables="$tables $s=$OUT/frames_$s.csv"
done
for sensor in vlp16 os1-64; do
  for s in ${CROSS_SEQS:-00 08}; do
    echo "== $s, second pass by $sensor"
    # shellcheck disable=SC2086
    nice -n 19 "$DSC" loop --sim "$s" $SIM_ARGS $drive --revisit-lateral 2.5 --revisit-sensor "$sensor" \
      --stride "$STRIDE" --frames-out "$OUT/frames_${s}_$sensor.csv" --out "$OUT/loops_${s}_$sensor.csv" \
      2>"$OUT/log_${s}_$sensor.txt"
    grep -E "verified loops" "$OUT/log_${s}_$sensor.txt" || true
    tables="$tables $s-hdl64e-to-$sensor=$OUT/frames_${s}_$sensor.csv"
  done
done
# shellcheck disable=SC2086
python3 "$(dirname "$0")/revisit_benchmark.py" $tables
