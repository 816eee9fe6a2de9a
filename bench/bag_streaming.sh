#!/bin/sh
# Streaming over a large ROS 1 bag: frames/s and peak memory of `dsc info` and `dsc loop` over a
# bag and over the KITTI folder holding the same scans.
#
#   bench/bag_streaming.sh DSC WORK [FRAMES=1100] [SIM=00]
#
# Renders FRAMES HDL-64E scans along KITTI trajectory SIM (dsc simulate --sim, the shared data's
# ground truth), writes them as an lz4-compressed bag (bench/kitti_to_rosbag.py, python3-rosbag),
# then runs each command under /usr/bin/time -v. Needs several GB in WORK.
set -eu
DSC=$1 WORK=$2 N=${3:-1100} SIM=${4:-00}
HERE=$(dirname "$0")
mkdir -p "$WORK"
[ -f "$WORK/kitti/velodyne/$(printf %06d $((N - 1))).bin" ] ||
  "$DSC" simulate --sim "$SIM" --frames "0:$N" --out "$WORK/kitti" --threads 2 >/dev/null
[ -f "$WORK/drive.bag" ] || /usr/bin/python3 "$HERE/kitti_to_rosbag.py" "$WORK/kitti" "$WORK/drive.bag" --compression lz4
du -sh "$WORK/kitti/velodyne" "$WORK/drive.bag"
measure() {  # label, command...
  label=$1; shift
  /usr/bin/time -v "$@" >"$WORK/$label.out" 2>"$WORK/$label.err" || { tail -5 "$WORK/$label.err"; exit 1; }
  wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$WORK/$label.err")
  rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$WORK/$label.err")
  echo "$label: wall $wall, peak RSS $((rss / 1024)) MiB"
}
measure info_bag "$DSC" info "$WORK/drive.bag"
measure loop_bag "$DSC" loop --input "$WORK/drive.bag" --threads 2 --threshold 0.51 --out "$WORK/loop_bag.csv"
measure loop_kitti "$DSC" loop --input "$WORK/kitti" --threads 2 --threshold 0.51 --out "$WORK/loop_kitti.csv"
cmp "$WORK/loop_bag.csv" "$WORK/loop_kitti.csv" && echo "same loops from the bag and the folder" ||
  echo "loops differ between the bag and the folder (the folder has poses; the CSVs are compared as text)"
