#!/bin/sh
# `dsc ros2` between a LiDAR driver and a back end, over loopback DDS only (CYCLONEDDS_URI, set
# by ctest, restricts Cyclone DDS to lo). DSC, PEER (ros2_peer), PYTHON, SHARED, HERE from ctest.
#  1. the 16 consecutive real KITTI 00 scans (skipped where ../shared/data is absent; then again,
#     continuing the map saved by the first pass) and a
#     simulated drive that passes a street twice, each replayed as PointCloud2 at 10 Hz with reliable
#     QoS: the loops a subscriber receives (both topics) and dsc ros2's CSV equal dsc loop's on the
#     same scans (compare_loops.py); every cloud processed; the publisher leaving ends the node.
#     With drifting odometry on a nav_msgs/msg/Odometry topic, the optimised path (nav_msgs/msg/Path)
#     equals dsc loop --optimize's trajectory.
#  2. another type on the topic, a best-effort publisher for a reliable subscription, no publisher
#     at all: a message naming the problem, exit 2.
#  3. SIGINT: the node stops, saves the map and exits 0; a publisher killed (no goodbye) is noticed
#     when its lease ends.
# Every wait is bounded (timeout), so a failure cannot hang the test.
set -eu
: "${DSC:?}" "${PEER:?}" "${PYTHON:?}" "${CYCLONEDDS_URI:?}"
case "$CYCLONEDDS_URI" in *cyclonedds-lo.xml) ;; *) echo "CYCLONEDDS_URI must be the loopback configuration"; exit 1 ;; esac
# A domain of its own (20..119; test_ros2 uses 120..219), so parallel runs do not meet.
ROS_DOMAIN_ID=$((20 + $$ % 100))
export ROS_DOMAIN_ID
# ... and topics of its own (a namespace per run), should two runs share a domain.
NS=/run$$
T=$(mktemp -d)
pids=""
cleanup() {
  for p in $pids; do kill "$p" 2>/dev/null || true; done
  rm -rf "$T"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$T"/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done
  exit 1
}
# wait_for FILE TEXT SECONDS: until FILE holds TEXT (bounded).
wait_for() {
  i=0
  while ! grep -q "$2" "$1" 2>/dev/null; do
    i=$((i + 1))
    [ "$i" -le $(($3 * 10)) ] || fail "no '$2' in $1 after $3 s"
    sleep 0.1
  done
}

# replay NAME INPUT MIN_LOOPS [dsc loop / dsc ros2 options]: dsc loop, then the same over DDS.
replay() {
  name=$1 input=$2 min=$3
  shift 3
  # dsc ros2 runs neither of the checks that use each frame's odometry (its odometry samples
  # settle after the frame): dsc loop runs without them here too.
  # shellcheck disable=SC2086
  "$DSC" loop --input "$input" --out "$T/$name.loop.csv" --consistency-seconds 0 --no-track-prediction ${LOOP_ARGS:-} "$@" \
    2>"$T/$name.dscloop.log" ||
    fail "dsc loop on $name"
  timeout 900 "$PEER" listen "$NS/dsc" "$T/$name.dds.csv" 900 "$T/$name.path.tum" 2>"$T/$name.listen.log" &
  listen=$!
  # shellcheck disable=SC2086
  timeout 900 "$DSC" ros2 --topic "$NS/lidar/points" --prefix "$NS/dsc" --reliable --until-publisher-leaves --wait-publisher 120 \
    --wait-subscribers 1 --out "$T/$name.ros2.csv" --latency-out "$T/$name.latency.csv" --save-db "$T/$name.dscdb" \
    ${ROS2_ARGS:-} "$@" 2>"$T/$name.ros2.log" &
  node=$!
  pids="$listen $node"
  # shellcheck disable=SC2086
  timeout 300 "$PEER" play "$input" "$NS/lidar/points" --hz 10 ${PLAY_ARGS:-} 2>"$T/$name.play.log" ||
    fail "$name: the replay failed"
  wait "$node" || fail "$name: dsc ros2 exited $?"
  wait "$listen" || fail "$name: the loop subscriber exited $?"
  pids=""
  frames=$(($(wc -l <"$T/$name.latency.csv") - 1))
  grep -q "stopped: the publisher of $NS/lidar/points left. $frames clouds received, $frames processed, 0 left unprocessed, 0 lost" \
    "$T/$name.ros2.log" || fail "$name: not every cloud was processed: $(grep stopped "$T/$name.ros2.log")"
  "$PYTHON" "$HERE/compare_loops.py" "$T/$name.loop.csv" "$T/$name.ros2.csv" "$T/$name.dds.csv" "$min" "$@" || fail "$name: loops differ"
  grep "latency" "$T/$name.ros2.log"
}

K="${SHARED:-}/kitti/consecutive/00_0000-0015"
if [ -d "$K/velodyne" ]; then
  # 1.56 s of driving: frames 0.5 s apart are candidates (4-5 m apart; the registration verifies them).
  replay kitti "$K" 1 --exclude-seconds 0.5
  [ "$(($(wc -l <"$T/kitti.latency.csv") - 1))" -eq 16 ] || fail "kitti: 16 clouds expected"
  # The same scans again, continuing the map saved by the first replay: every frame a loop to its
  # counterpart, ids after the map's, as dsc loop --load-db gives them.
  replay kitti2 "$K" 12 --exclude-seconds 0.5 --load-db "$T/kitti.dscdb"
else
  echo "skipping the real KITTI scans: $K is absent"
fi

# A street driven twice (16 frames each, 1.2 m apart), the second pass 120 s later, 0.8 m to the
# side and turned 4 degrees: loops between the passes. KITTI's calibration; camera-0 poses.
"$PYTHON" - "$T" <<'EOF'
import math, sys
d = sys.argv[1]
Tr = [[4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02],
      [-7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02],
      [9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01],
      [0, 0, 0, 1]]
def mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def rigid_inverse(A):
    R = [[A[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(R[i][k] * A[k][3] for k in range(3)) for i in range(3)]
    return [R[0] + [t[0]], R[1] + [t[1]], R[2] + [t[2]], [0, 0, 0, 1]]
with open(d + "/calib.txt", "w") as f:
    f.write("Tr: " + " ".join("%.12e" % v for row in Tr[:3] for v in row) + "\n")
with open(d + "/poses.txt", "w") as p, open(d + "/times.txt", "w") as t:
    for k in range(32):
        pass_, j = divmod(k, 16)
        c, s = math.cos(math.radians(4.0) * pass_), math.sin(math.radians(4.0) * pass_)
        L = [[c, -s, 0, 1.2 * j + 0.5 * pass_], [s, c, 0, 0.8 * pass_], [0, 0, 1, 0], [0, 0, 0, 1]]
        P = mul(mul(Tr, L), rigid_inverse(Tr))  # the KITTI Tr is a rotation to 1e-9
        p.write(" ".join("%.12e" % v for row in P[:3] for v in row) + "\n")
        t.write("%.6f\n" % (120.0 * pass_ + 0.1 * j))
EOF
"$DSC" simulate --poses "$T/poses.txt" --times "$T/times.txt" --calib "$T/calib.txt" --sim-seed 3 --out "$T/drive" \
  >"$T/simulate.log" 2>&1 || fail "dsc simulate"
replay sim "$T/drive" 4
[ "$(($(wc -l <"$T/sim.latency.csv") - 1))" -eq 32 ] || fail "sim: 32 clouds expected"

# The pose graph: drifting odometry (dsc loop --simulate-drift, TUM) published beside the clouds as
# nav_msgs/msg/Odometry; the path dsc ros2 publishes at the end (nav_msgs/msg/Path) and writes
# (--out-trajectory) is dsc loop's optimised trajectory from the same odometry and loops.
"$DSC" loop --input "$T/drive" --simulate-drift 1 --odometry-format tum --out-odometry "$T/odometry.tum" \
  >/dev/null 2>"$T/drift.log" || fail "the drifting odometry"
LOOP_ARGS="--odometry $T/odometry.tum --odometry-format tum --optimize --out-trajectory $T/graph.loop.tum" \
  ROS2_ARGS="--odometry-topic $NS/odom --out-trajectory $T/graph.ros2.tum" \
  PLAY_ARGS="--odometry $T/odometry.tum $NS/odom" replay graph "$T/drive" 4
grep -q "published the optimised path of 32 frames" "$T/graph.ros2.log" || fail "graph: $(cat "$T/graph.ros2.log")"
"$PYTHON" "$HERE/compare_loops.py" --paths "$T/odometry.tum" "$T/graph.loop.tum" "$T/graph.ros2.tum" "$T/graph.path.tum" ||
  fail "graph: the optimised paths differ"

# refused NAME TEXT PUBLISHER... : dsc ros2 beside PUBLISHER (a ros2_peer command line) must exit 2
# with TEXT in its message. DSC_ARGS: dsc ros2's options.
refused() {
  name=$1 text=$2
  shift 2
  timeout 120 "$PEER" "$@" 2>/dev/null &
  pids=$!
  rc=0
  # shellcheck disable=SC2086
  timeout 120 "$DSC" ros2 $DSC_ARGS 2>"$T/$name.log" >/dev/null || rc=$?
  kill "$pids" 2>/dev/null || true
  pids=""
  [ "$rc" -eq 2 ] || fail "$name: exit $rc, not 2"
  grep -q "$text" "$T/$name.log" || fail "$name: $(cat "$T/$name.log")"
}
# Another type on the topic: exit 2, naming both types.
DSC_ARGS="--topic $NS/wrong/loop_pose" refused wrong \
  "sends geometry_msgs::msg::dds_::PoseWithCovarianceStamped_, not sensor_msgs::msg::dds_::PointCloud2_" \
  publish-loops "$NS/wrong" 100
# A best-effort publisher (the SensorDataQoS of most drivers) and a reliable subscription.
DSC_ARGS="--topic $NS/lidar/be --reliable" refused qos "sends best effort and this subscription asks for reliable" \
  play "$T/drive" "$NS/lidar/be" --best-effort --hz 1 --wait-subscribers 0

# No publisher at all.
rc=0
timeout 120 "$DSC" ros2 --topic "$NS/nobody" --wait-publisher 1 2>"$T/none.log" >/dev/null || rc=$?
[ "$rc" -eq 2 ] || fail "no publisher: exit $rc, not 2"
grep -q "no publisher of $NS/nobody (rt$NS/nobody, sensor_msgs::msg::dds_::PointCloud2_) in DDS domain $ROS_DOMAIN_ID" \
  "$T/none.log" || fail "no publisher: $(cat "$T/none.log")"

# ends_cleanly NAME PID TEXT: dsc ros2 (PID, log NAME.log) exits 0 saying TEXT.
ends_cleanly() {
  rc=0
  wait "$2" || rc=$?
  pids=""
  [ "$rc" -eq 0 ] || fail "$1: exit $rc, not 0"
  grep -q "$3" "$T/$1.log" || fail "$1: $(cat "$T/$1.log")"
}

# SIGINT after the replay: the map is saved with every frame processed, exit 0.
timeout 300 "$DSC" ros2 --topic "$NS/lidar/int" --save-db "$T/int.dscdb" --out "$T/int.csv" 2>"$T/int.log" &
node=$!
pids=$node
timeout 300 "$PEER" play "$T/drive" "$NS/lidar/int" --hz 20 2>/dev/null || fail "SIGINT: the replay failed"
wait_for "$T/int.log" "first cloud" 120
kill -INT "$node"
ends_cleanly int "$node" "stopped: interrupted (SIGINT)"
processed=$(sed -n 's/.* \([0-9]*\) processed.*/\1/p' "$T/int.log")
grep -q "saved $processed entries to $T/int.dscdb" "$T/int.log" || fail "SIGINT: map of $processed frames not saved"
[ -s "$T/int.dscdb" ] || fail "SIGINT: no map file"
head -1 "$T/int.csv" | grep -q "^query_frame,match_frame," || fail "SIGINT: no CSV"

# A publisher killed without a goodbye: its lease ends (10 s by default) and the node stops.
timeout 300 "$DSC" ros2 --topic "$NS/lidar/kill" --until-publisher-leaves 2>"$T/kill.log" >/dev/null &
node=$!
"$PEER" play "$T/drive" "$NS/lidar/kill" --hz 1 2>/dev/null &  # no timeout wrapper: the kill must hit it (32 s at most)
player=$!
pids="$node $player"
wait_for "$T/kill.log" "first cloud" 120
kill -KILL "$player"
ends_cleanly kill "$node" "stopped: the publisher of $NS/lidar/kill left"
received=$(sed -n 's/.* left\. \([0-9]*\) clouds received.*/\1/p' "$T/kill.log")
[ "$received" -lt 32 ] || fail "killed publisher: all $received clouds came, the publisher was not killed mid-stream"
echo "ros2_loopback: all passed"
