#!/bin/sh
# The CLI on the recordings of make_fixtures.sh: DSC=<dsc binary> FX=<fixtures folder>.
# describe / loop over a bag, a db3, an MCAP and a PLY folder give byte-identical outputs to the
# KITTI folder of the same frames; info, pairs; bad input exits 2 and leaves no output.
set -u
[ -f "$FX/kitti/poses.txt" ] || { echo "no fixtures in $FX"; exit 1; }
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$DSC" describe --random-init 1 --input "$FX/kitti" --out "$T/ref.dscd" >/dev/null 2>&1 || fail "describe kitti"
# The readers are compared: the checks that use the folder's poses as odometry (the recordings
# carry none) are off in both runs.
LOOP_READER="--method sc --exclude-seconds 0.15 --consistency-seconds 0 --no-track-prediction"
# shellcheck disable=SC2086
"$DSC" loop $LOOP_READER --input "$FX/kitti" --out "$T/ref.csv" 2>/dev/null || fail "loop kitti"
mkdir "$T/unpacked"
export TMPDIR="$T/unpacked"  # the decompressed copies of ros2_zstd_file's storage files: none may stay
for IN in bag_lz4.bag bag_odd.bag ros2_dir ros2_zstd_file ros2_zstd_message mcap_zstd_file mcap_zstd_message zstd.mcap \
  ply_ascii; do
  "$DSC" describe --random-init 1 --input "$FX/$IN" --out "$T/$IN.dscd" >/dev/null 2>&1 || fail "describe $IN"
  cmp -s "$T/ref.dscd" "$T/$IN.dscd" || fail "descriptors of $IN differ from the KITTI folder's"
  # shellcheck disable=SC2086
  "$DSC" loop $LOOP_READER --sequence "$FX/$IN" --out "$T/$IN.csv" 2>/dev/null || fail "loop $IN"
  cmp -s "$T/ref.csv" "$T/$IN.csv" || fail "loop closures of $IN differ from the KITTI folder's"
done

# Livox CustomMsg in each container: the descriptors of the same points in a KITTI folder.
"$DSC" describe --random-init 1 --input "$FX/livox_kitti" --out "$T/livox_ref.dscd" >/dev/null 2>&1 || fail "describe livox_kitti"
for IN in livox.bag livox2.bag livox.db3 livox.mcap; do
  "$DSC" describe --random-init 1 --input "$FX/$IN" --out "$T/$IN.dscd" >/dev/null 2>&1 || fail "describe $IN"
  cmp -s "$T/livox_ref.dscd" "$T/$IN.dscd" || fail "descriptors of $IN differ from the KITTI folder's"
done
"$DSC" info "$FX/livox2.bag" > "$T/livox_info.txt" || fail "info livox2.bag"
grep -q "/livox/lidar .*livox_ros_driver2/CustomMsg .* 4 messages" "$T/livox_info.txt" || fail "info livox topics: $(cat "$T/livox_info.txt")"
grep -q "^fields:  x:float32 y:float32 z:float32 reflectivity:uint8 tag:uint8 line:uint8 offset_time:uint32" "$T/livox_info.txt" ||
  fail "info livox fields: $(cat "$T/livox_info.txt")"

"$DSC" info "$FX/bag_lz4.bag" > "$T/info.txt" || fail "info"
grep -q "^kind:    rosbag" "$T/info.txt" || fail "info kind"
grep -q "/velodyne_points .*sensor_msgs/PointCloud2 .* 4 messages" "$T/info.txt" || fail "info topics"
grep -q "^frames:  4" "$T/info.txt" || fail "info frames"
grep -q "^fields:  x:float32 y:float32 z:float32 intensity:float32" "$T/info.txt" || fail "info fields"
grep -q "^poses:   none" "$T/info.txt" || fail "info poses"
"$DSC" info --poses "$FX/tum.txt" --poses-format tum "$FX/ros2.db3" | grep -q "^poses:   4 from" || fail "info poses tum"

# KITTI camera poses with their calib.txt: the very ground truth of the folder, so the same pairs.
"$DSC" pairs --input "$FX/bag_none.bag" --poses "$FX/kitti/poses.txt" --min-index-gap 0 \
  --time-rule none --out "$T/bag_pairs.txt" >/dev/null || fail "pairs bag"
"$DSC" pairs --input "$FX/zstd.mcap" --poses "$FX/tum.txt" --poses-format tum --min-index-gap 0 \
  --time-rule none --out "$T/tum_pairs.txt" >/dev/null || fail "pairs mcap + tum"
[ -s "$T/tum_pairs.txt" ] || fail "no pairs from TUM poses"
"$DSC" pairs --input "$FX/kitti" --min-index-gap 0 --time-rule none --out "$T/kitti_pairs.txt" >/dev/null || fail "pairs kitti"
cmp -s "$T/bag_pairs.txt" "$T/kitti_pairs.txt" || fail "pairs from TUM poses differ from the KITTI folder's"
[ -s "$T/bag_pairs.txt" ] || fail "no pairs"
# dsc eval on the bag with that ground truth and pair file scores as on the KITTI folder.
"$DSC" eval --input "$FX/bag_none.bag" --poses "$FX/kitti/poses.txt" --pairs-file "$T/bag_pairs.txt" \
  --time-rule none --min-index-gap 0 --methods sc --no-cache --no-plots --out "$T/ev_bag" >/dev/null 2>&1 || fail "eval bag"
"$DSC" eval --input "$FX/kitti" --pairs-file "$T/bag_pairs.txt" --time-rule none --min-index-gap 0 --methods sc \
  --no-cache --no-plots --out "$T/ev_kitti" >/dev/null 2>&1 || fail "eval kitti"
cut -d, -f1-3,5-15 "$T/ev_bag/results.csv" > "$T/ev_bag.csv"
cut -d, -f1-3,5-15 "$T/ev_kitti/results.csv" > "$T/ev_kitti.csv"
[ "$(wc -l < "$T/ev_bag.csv")" -ge 2 ] && cmp -s "$T/ev_bag.csv" "$T/ev_kitti.csv" || fail "eval of the bag differs from the KITTI folder's"

# Bad input: exit 2, no output file.
"$DSC" describe --random-init 1 --input "$FX/bag_noz.bag" --out "$T/bad1" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad1" ] || fail "cloud without z"
"$DSC" loop --method sc --input "$FX/bag_two.bag" --out "$T/bad2" 2>"$T/err2"
[ $? -eq 2 ] && [ ! -e "$T/bad2" ] || fail "two PointCloud2 topics"
grep -q "bag_two.bag: several LiDAR topics" "$T/err2" || fail "message of two topics"
head -c 100000 "$FX/bag_lz4.bag" > "$T/cut.bag"
"$DSC" describe --random-init 1 --input "$T/cut.bag" --out "$T/bad3" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad3" ] || fail "truncated bag"
"$DSC" pairs --input "$FX/bag_none.bag" --out "$T/bad4" 2>/dev/null
[ $? -eq 2 ] && [ ! -e "$T/bad4" ] || fail "pairs without poses"
# A storage file compressed by file that decompresses beyond --max-file-mib: exit 2 naming it.
"$DSC" describe --random-init 1 --input "$FX/ros2_zstd_file" --max-file-mib 1 --out "$T/bad5" 2>"$T/err5"
[ $? -eq 2 ] && [ ! -e "$T/bad5" ] || fail "storage file beyond --max-file-mib"
grep -q "ros2_zstd_file_0.db3.zstd: the compressed storage file declares [0-9]* bytes uncompressed, more than the limit of 1048576" "$T/err5" ||
  fail "message of a storage file beyond --max-file-mib: $(cat "$T/err5")"
[ -z "$(ls "$T/unpacked")" ] || fail "decompressed copies left in TMPDIR: $(ls "$T/unpacked")"
[ -z "$(ls "$T" | grep tmp)" ] || fail "temporary file left behind"
echo "sources_cli: ok"
