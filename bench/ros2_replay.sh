#!/bin/sh
# dsc ros2 over loopback DDS: clouds replayed at HZ with reliable QoS, every frame's latency from
# receipt to loop message, clouds received / processed / lost (docs/ros2.md, the latency table).
#
#   bench/ros2_replay.sh BUILD WORK [INPUT] [HZ=10] [dsc ros2 options...]
#
# INPUT: any dsc input (default: FRAMES=300 HDL-64E scans rendered along KITTI 00, dsc simulate).
# The replay is BUILD/tests/ros2/ros2_peer (built with the tests). Loopback only: CYCLONEDDS_URI
# is tests/ros2/cyclonedds-lo.xml.
set -eu
BUILD=$1 WORK=$2 INPUT=${3:-} HZ=${4:-10}
[ $# -ge 4 ] && shift 4 || shift $#
HERE=$(cd "$(dirname "$0")/.." && pwd)
export CYCLONEDDS_URI="file://$HERE/tests/ros2/cyclonedds-lo.xml"
export ROS_DOMAIN_ID=$((20 + $$ % 100))
mkdir -p "$WORK"
if [ -z "$INPUT" ]; then
  INPUT=$WORK/sim00
  N=${FRAMES:-300}
  [ -f "$INPUT/velodyne/$(printf %06d $((N - 1))).bin" ] ||
    "$BUILD/bin/dsc" simulate --sim 00 --frames "0:$N" --out "$INPUT" >/dev/null 2>&1
fi
timeout 3600 "$BUILD/bin/dsc" ros2 --topic /points --reliable --until-publisher-leaves --wait-publisher 120 \
  --out "$WORK/loops.csv" --latency-out "$WORK/latency.csv" "$@" 2>"$WORK/ros2.log" &
node=$!
timeout 3600 "$BUILD/tests/ros2/ros2_peer" play "$INPUT" /points --hz "$HZ" 2>"$WORK/play.log"
wait "$node"
grep -E "stopped|latency" "$WORK/ros2.log"
uptime
