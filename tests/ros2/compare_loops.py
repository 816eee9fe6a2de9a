"""compare_loops.py LOOP.csv ROS2.csv DDS.csv MIN_LOOPS [OPTIONS]: the loops of `dsc ros2` equal `dsc loop`'s.

LOOP.csv: `dsc loop --out` on the recording; ROS2.csv: `dsc ros2 --out` on the same recording
replayed over DDS (the same CSV: must be byte for byte the same); DDS.csv: what a subscriber
received on <prefix>/loop_closure and <prefix>/loop_pose (ros2_peer listen, %.17g). Every loop of
LOOP.csv must have come on both topics: the same frames and stamps, the pose and the information
equal to the digits LOOP.csv prints (9 and 6 significant), the covariance the inverse of the
information.

compare_loops.py --paths ODOMETRY.tum LOOP.tum ROS2.tum DDS.tum: dsc ros2's optimised path (its
--out-trajectory and the nav_msgs/msg/Path received) equals dsc loop's --out-trajectory, and
differs from the odometry it was optimised from.

OPTIONS are the runs' options: with --load-db the query times of the CSVs are the
stamps shifted by one offset (after the loaded map's last time). Exit 1 with the first difference.
"""
import csv
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def close(a, b, digits):
    return abs(a - b) <= 10.0 ** (1 - digits) * max(abs(a), abs(b)) + 1e-12


def full_matrix(upper):
    """A symmetric 6x6 from its upper triangle, row by row."""
    M = [[0.0] * 6 for _ in range(6)]
    k = 0
    for a in range(6):
        for b in range(a, 6):
            M[a][b] = M[b][a] = upper[k]
            k += 1
    return M


def main():
    loop_path, ros2_path, dds_path, min_loops = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    continued = "--load-db" in sys.argv[5:]
    loop_text = open(loop_path).read()
    ros2_text = open(ros2_path).read()
    if loop_text != ros2_text:
        a, b = loop_text.splitlines(), ros2_text.splitlines()
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                fail("dsc ros2's CSV differs from dsc loop's at line %d:\n  %s\n  %s" % (i + 1, x, y))
        fail("dsc ros2's CSV has %d lines, dsc loop's %d" % (len(b), len(a)))
    rows = list(csv.reader(loop_text.splitlines()))[1:]
    if len(rows) < min_loops:
        fail("dsc loop found %d loops, the test needs at least %d" % (len(rows), min_loops))
    dds = list(csv.reader(open(dds_path).read().splitlines()))[1:]
    full = [r for r in dds if r[0] == "loop_closure"]
    pose = [r for r in dds if r[0] == "loop_pose"]
    if len(full) != len(rows) or len(pose) != len(rows):
        fail("%d loops in dsc loop's CSV, %d loop_closure and %d loop_pose messages received"
             % (len(rows), len(full), len(pose)))
    for k, (r, f, p) in enumerate(zip(rows, full, pose)):
        q, m = int(r[0]), int(r[1])
        if (int(f[1]), int(f[2])) != (q, m):
            fail("loop %d: frames %s,%s in the message, %d,%d in dsc loop" % (k, f[1], f[2], q, m))
        qt = int(f[3]) + 1e-9 * int(f[4])
        mt = int(f[5]) + 1e-9 * int(f[6])
        # The map's times of new frames are their stamps + one offset (0 but after a loaded map).
        if k == 0:
            offset = float(r[13]) - qt
            if not continued and abs(offset) > 1e-6:
                fail("loop 0: query stamp %.9f, dsc loop's time %s" % (qt, r[13]))
        if abs(qt + offset - float(r[13])) > 1e-6 or abs(mt - float(r[14])) > 1e-6:
            fail("loop %d: stamps %.9f %.9f (+ %.6f), dsc loop's times %s %s" % (k, qt, mt, offset, r[13], r[14]))
        if p[3:7] != f[3:7] or p[7] != f[7]:
            fail("loop %d: loop_pose stamps / frame differ from loop_closure's" % k)
        # x y z qx qy qz qw (the CSV at 9 significant digits); the sign of a quaternion is free.
        mine = [float(v) for v in r[4:11]]
        for name, msg in (("loop_closure", f), ("loop_pose", p)):
            got = [float(v) for v in msg[8:15]]
            sign = 1.0 if sum(a * b for a, b in zip(got[3:], mine[3:])) >= 0 else -1.0
            got = got[:3] + [sign * v for v in got[3:]]
            for j in range(7):
                if not close(got[j], mine[j], 8):
                    fail("loop %d (%s): pose value %d is %.17g, dsc loop has %s" % (k, name, j, got[j], r[4 + j]))
        # distance, fitness, rmse
        for j, col in ((15, 2), (17, 11), (18, 12)):
            if not close(float(f[j]), float(r[col]), 6 if col == 2 else 8):
                fail("loop %d: column %d is %s, dsc loop has %s" % (k, col, f[j], r[col]))
        info_loop = [float(v) for v in r[15:36]]
        info_msg = [float(v) for v in f[19:40]]
        for j in range(21):
            if not close(info_msg[j], info_loop[j], 6):
                fail("loop %d: information %d is %.17g, dsc loop has %.6g" % (k, j, info_msg[j], info_loop[j]))
        I = full_matrix(info_msg)
        C = full_matrix([float(v) for v in f[40:61]])
        CI = [[sum(C[a][c] * I[c][b] for c in range(6)) for b in range(6)] for a in range(6)]
        if max(abs(CI[a][b] - (a == b)) for a in range(6) for b in range(6)) > 1e-6:
            fail("loop %d: the covariance is not the inverse of the information" % k)
        if p[40:61] != f[40:61]:
            fail("loop %d: loop_pose's covariance differs from loop_closure's" % k)
    print("%d loops: dsc ros2 over DDS equals dsc loop (CSV byte for byte; poses, information, covariance, stamps of "
          "both messages)" % len(rows))


def read_tum(path):
    return [[float(v) for v in line.split()] for line in open(path) if line.strip() and not line.startswith("#")]


def paths():
    odometry, loop, ros2, dds = (read_tum(p) for p in sys.argv[2:6])
    if not (len(loop) == len(ros2) == len(dds) == len(odometry)) or not loop:
        fail("paths of %d (odometry), %d (dsc loop), %d (dsc ros2), %d (received) poses"
             % (len(odometry), len(loop), len(ros2), len(dds)))
    moved = 0.0
    for k, (o, a, b, c) in enumerate(zip(odometry, loop, ros2, dds)):
        for name, other in (("dsc ros2's --out-trajectory", b), ("the received path", c)):
            if abs(other[0] - a[0]) > 1e-6:
                fail("pose %d: %s at %.9f s, dsc loop's at %.9f s" % (k, name, other[0], a[0]))
            sign = 1.0 if sum(x * y for x, y in zip(other[4:8], a[4:8])) >= 0 else -1.0
            err = max([abs(other[j] - a[j]) for j in (1, 2, 3)] + [abs(sign * other[j] - a[j]) for j in (4, 5, 6, 7)])
            if err > 1e-6:
                fail("pose %d: %s differs from dsc loop's by %.3g" % (k, name, err))
        moved = max(moved, max(abs(o[j] - a[j]) for j in (1, 2, 3)))
    if moved < 1e-3:
        fail("the optimised path is the odometry (largest change %.3g m): nothing was tested" % moved)
    print("%d poses: dsc ros2's optimised path equals dsc loop's (the odometry moved by up to %.3f m)" % (len(loop), moved))


if sys.argv[1] == "--paths":
    paths()
else:
    main()
