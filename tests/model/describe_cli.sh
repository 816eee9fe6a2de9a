#!/bin/sh
# `dsc describe` end to end: DSC=<dsc binary> SHARED=<shared data> describe_cli.sh
# Exit 77 (skipped) without the real KITTI scans.
set -u
SCAN="$SHARED/kitti/sequences/00/velodyne/000000.bin"
[ -f "$SCAN" ] || { echo "shared data absent: skipped"; exit 77; }
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$DSC" describe --random-init 1 --input "$SCAN" --out "$T/one.dscd" || fail "scan file"
# 28 + len("dsc") + 1 x (8 + 256 x 4) bytes
[ "$(wc -c < "$T/one.dscd")" -eq 1063 ] || fail "size of one.dscd"
"$DSC" describe --random-init 1 --input "$SHARED/kitti/sequences/00" --allow-sparse --threads 2 \
  --out "$T/seq.dscd" 2>/dev/null || fail "sparse sequence"
[ "$(wc -c < "$T/seq.dscd")" -eq $((31 + 11 * 1032)) ] || fail "size of seq.dscd"

# Bad input: exit 2 and no output file.
"$DSC" describe --random-init 1 --input "$SHARED/kitti/sequences/00" --out "$T/bad1" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad1" ] || fail "partial sequence without --allow-sparse"
echo "not a model" > "$T/model.pt"
"$DSC" describe --model "$T/model.pt" --input "$SCAN" --out "$T/bad2" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad2" ] || fail "corrupt model"
"$DSC" describe --random-init 1 --input "$T/missing.bin" --out "$T/bad3" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad3" ] || fail "missing input"
DSC_MODEL="$T/nothing.pt" "$DSC" describe --input "$SCAN" --out "$T/bad4" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad4" ] || fail "missing default model"
# PointNetVLAD (--method), in every build from the shipped model: 28 + len("pointnetvlad") + 1 x
# (8 + 256 x 4) bytes; a DSC model file given as its model is refused naming the file. Random
# weights are the LibTorch network's: a build without it refuses --random-init saying so.
"$DSC" describe --method pointnetvlad --input "$SCAN" --out "$T/pnv.dscd" || fail "pointnetvlad, shipped model"
[ "$(wc -c < "$T/pnv.dscd")" -eq 1072 ] || fail "size of pnv.dscd"
cp "$T/model.pt" "$T/pnv.dscm"
"$DSC" describe --method pointnetvlad --pointnetvlad-model "$T/pnv.dscm" --input "$SCAN" --out "$T/bad5" 2>"$T/bad5.err"
[ $? -eq 2 ] && [ ! -e "$T/bad5" ] && grep -q "$T/pnv.dscm" "$T/bad5.err" || fail "corrupt PointNetVLAD model"
rm -f "$T/bad5.err"
if "$DSC" describe --method pointnetvlad --random-init 1 --input "$SCAN" --out "$T/pnvr.dscd" 2>"$T/pnv.err"; then
  [ "$(wc -c < "$T/pnvr.dscd")" -eq 1072 ] || fail "size of pnvr.dscd"
else
  [ $? -eq 2 ] && [ ! -e "$T/pnvr.dscd" ] && grep -q "needs the LibTorch network" "$T/pnv.err" ||
    fail "pointnetvlad --random-init in a build without LibTorch"
fi
rm -f "$T/pnv.err"
[ -z "$(ls "$T" | grep tmp)" ] || fail "temporary file left behind"
echo "describe_cli: ok"
