#!/bin/sh
# FULL=<dsc of the full build> LIGHT=<dsc of the light build> SRC=<source dir> light_build.sh:
# the same bytes out of both (DSC, Scan Context and PointNetVLAD), from the CLIs and from the light
# build installed as a library.
set -u
[ -x "$LIGHT" ] || { echo "no light build ($LIGHT; make light builds it): skipped"; exit 77; }
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
unset DSC_MODEL DSC_DATA
SHIPPED="$(dirname "$FULL")/../share/dsc/data"

# The light tool has no simulator and no training.
"$LIGHT" --help > "$T/help.txt" 2>&1 || fail "light dsc --help"
grep -q "^ *describe" "$T/help.txt" && grep -q "^ *loop" "$T/help.txt" || fail "light build lacks describe or loop"
if grep -q "^ *simulate\|^ *train" "$T/help.txt"; then fail "light build has dsc simulate or train"; fi

# Scans: 12 frames simulated along 07's start (the car waits there: near-duplicate places) and,
# where the shared data is present, the real KITTI scans of 00.
"$FULL" simulate --sequence "$SHIPPED/kitti/sequences/07" --frames 0:12 --out "$T/sim" > /dev/null 2>&1 ||
  fail "simulate"
run() {  # run NAME BINARY
  n=$1 b=$2
  "$b" describe --input "$T/sim" --threads 2 --out "$T/$n.sim.dscd" > /dev/null 2>&1 || fail "$b describe"
  "$b" describe --input "$T/sim/velodyne/000003.bin" --out "$T/$n.one.dscd" > /dev/null || fail "$b describe one"
  # Unverified (the light build has no Open3D: it refuses to verify, checked below).
  "$b" loop --input "$T/sim" --method dsc --threshold 2 --exclude-seconds 0 --no-verify --out "$T/$n.loop.csv" \
    > /dev/null 2>&1 || fail "$b loop dsc"
  "$b" loop --input "$T/sim" --method sc --threshold 2 --exclude-seconds 0 --no-verify --out "$T/$n.sc.csv" \
    > /dev/null 2>&1 || fail "$b loop sc"
  # PointNetVLAD from the shipped model: the same fast path in both builds.
  "$b" describe --method pointnetvlad --input "$T/sim" --threads 2 --out "$T/$n.pnv.dscd" > /dev/null 2>&1 ||
    fail "$b describe --method pointnetvlad"
  if [ -d "$SHARED/kitti/sequences/00/velodyne" ]; then
    "$b" describe --input "$SHARED/kitti/sequences/00" --allow-sparse --out "$T/$n.real.dscd" > /dev/null 2>&1 ||
      fail "$b describe real"
  fi
}
run full "$FULL"
run light "$LIGHT"
# What the light build lacks, it says (exit 2 and the option to drop), and writes nothing.
"$LIGHT" loop --input "$T/sim" --method sc --out "$T/refused.csv" > /dev/null 2> "$T/refused.txt"
[ $? -eq 2 ] && grep -q -- "--no-verify" "$T/refused.txt" && [ ! -e "$T/refused.csv" ] ||
  { cat "$T/refused.txt"; fail "light loop without --no-verify: not refused with exit 2"; }
"$LIGHT" describe --method pointnetvlad --random-init 1 --input "$T/sim" --out "$T/refused.dscd" > /dev/null \
  2> "$T/refused.txt"
[ $? -eq 2 ] && grep -q "needs the LibTorch network" "$T/refused.txt" && [ ! -e "$T/refused.dscd" ] ||
  { cat "$T/refused.txt"; fail "light pointnetvlad --random-init: not refused with exit 2"; }
F=full L=light
for k in sim.dscd one.dscd loop.csv sc.csv pnv.dscd; do
  [ -s "$T/$F.$k" ] || fail "empty $k"
  cmp "$T/$F.$k" "$T/$L.$k" || fail "$k differs between the builds"
done
[ "$(wc -l < "$T/$F.loop.csv")" -ge 5 ] || fail "too few loop closures to compare"
[ ! -e "$T/$F.real.dscd" ] || cmp "$T/$F.real.dscd" "$T/$L.real.dscd" || fail "real scans differ between the builds"
# The light build's package: find_package(dsc) without LibTorch, the same bytes from the library.
cmake --install "$(dirname "$(dirname "$LIGHT")")" --prefix "$T/light-prefix" > /dev/null || fail "install light"
for heavy in Torch torch Open3D Ceres embree faiss CAIRO; do
  grep -q "$heavy" "$T/light-prefix/lib/cmake/dsc/"dscTargets*.cmake && fail "the light package names $heavy"
done
cmake -S "$SRC/examples/consumer" -B "$T/consumer" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=$T/light-prefix" \
  > "$T/consumer.log" 2>&1 || { cat "$T/consumer.log"; fail "consumer configure (light)"; }
cmake --build "$T/consumer" > "$T/consumer.log" 2>&1 || { tail -30 "$T/consumer.log"; fail "consumer build (light)"; }
"$T/consumer/dsc_consumer" "$T/sim/velodyne/000003.bin" "$T/light-prefix/share/dsc/models/dsc-default.dscm" \
  "$T/lib.one.dscd" > /dev/null || fail "consumer run (light)"
cmp "$T/full.one.dscd" "$T/lib.one.dscd" || fail "light library and full CLI descriptors differ"
echo "light_build_identical: ok"
