#!/usr/bin/env bash
# Streaming measurement of the recording readers: simulates FRAMES scans along a trajectory,
# writes them as a KITTI folder and as ROS 1 bags (uncompressed and lz4), and runs `dsc loop`
# (Scan Context, 1 thread) over each under /usr/bin/time -v: frames/s and peak memory (RSS).
#
#   scripts/bench_streaming.sh BUILD OUT [FRAMES=1000] [SEQUENCE=../shared/data/kitti/sequences/00] [SENSOR=vlp16]
set -euo pipefail
BUILD=$1 OUT=$2 FRAMES=${3:-1000}
HERE=$(cd "$(dirname "$0")" && pwd)
SEQ=${4:-$HERE/../../shared/data/kitti/sequences/00}
SENSOR=${5:-vlp16}
DSC=$BUILD/apps/dsc/dsc
mkdir -p "$OUT"
if [ ! -f "$OUT/kitti/velodyne/$(printf %06d $((FRAMES - 1))).bin" ]; then
  "$DSC" simulate --sequence "$SEQ" --frames 0:"$FRAMES" --sensor "$SENSOR" --out "$OUT/kitti"
fi
for c in none lz4; do
  [ -f "$OUT/$c.bag" ] || /usr/bin/python3 "$HERE/kitti_to_rosbag.py" "$OUT/kitti" "$OUT/$c.bag" --compression "$c"
done
du -sh "$OUT/kitti/velodyne" "$OUT"/*.bag
for IN in kitti none.bag lz4.bag; do
  /usr/bin/time -v "$DSC" loop --method sc --threads 1 --input "$OUT/$IN" --out "$OUT/$IN.csv" 2> "$OUT/$IN.time"
  rate=$(grep -o '([0-9.]* frames/s)' "$OUT/$IN.time" | tail -1)
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.0f MiB", $2 / 1024}' "$OUT/$IN.time")
  echo "$IN: $rate, peak RSS $rss"
done
cmp "$OUT/kitti.csv" "$OUT/none.bag.csv" && cmp "$OUT/kitti.csv" "$OUT/lz4.bag.csv" && echo "loop closures identical"
