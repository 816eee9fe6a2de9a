#!/bin/sh
# make_fixtures.sh OUT: the recordings of tests/sources (make_fixtures.py) from the first four real
# KITTI 00 scans of the shared data, or, where that is absent, from four simulated scans
# (`dsc simulate` along the built-in demo trajectory). DSC=<dsc binary> SHARED=<shared data>.
set -eu
OUT=$1
REAL="$SHARED/kitti/sequences/00"
HERE=$(dirname "$0")
if [ -f "$REAL/velodyne/000000.bin" ]; then
  SRC=$REAL
else
  rm -rf "$OUT.sim"
  "$DSC" simulate --sequence "$HERE/../../data/demo" --frames 0:4 --out "$OUT.sim" >/dev/null
  SRC=$OUT.sim
fi
/usr/bin/python3 "$HERE/make_fixtures.py" "$SRC" "$OUT" --frames 4
