#!/usr/bin/env python3
"""Planar (x, y, yaw) error of verified loops against ground truth, for simulated sequences.

The simulator renders every frame at the road height of its world with the road's pitch and roll
(docs/simulator.md: only x, y and yaw of a pose are used), while the raw KITTI poses' heights of
two passes over one place can disagree by metres (08). `dsc loop --sim` measures its pose errors
against the poses the scans were rendered at; this script compares the loops' relative poses in
x, y and yaw only with the relative LiDAR poses of poses.txt (camera-0 poses turned into LiDAR
poses with calib.txt's Tr), a check that needs no simulator.

  tools/experiments/loop_planar_errors.py LOOPS.csv SEQUENCE_DIR   -> median / p95 (m, deg), count
"""
import csv
import math
import sys


def mat(rows):
    return [list(r) for r in rows]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def inv(m):
    rt = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(rt[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [rt[0] + [t[0]], rt[1] + [t[1]], rt[2] + [t[2]], [0, 0, 0, 1]]


def planar(m):
    return m[0][3], m[1][3], math.atan2(m[1][0], m[0][0])


def quat_pose(x, y, z, qx, qy, qz, qw):
    return [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw), x],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw), y],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy), z], [0, 0, 0, 1]]


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))] if v else float("nan")


def main():
    loops, seq = sys.argv[1], sys.argv[2]
    poses = [list(map(float, l.split())) for l in open(f"{seq}/poses.txt") if l.strip()]
    tr = None
    for l in open(f"{seq}/calib.txt"):
        if l.startswith("Tr:"):
            v = list(map(float, l.split()[1:]))
            tr = [v[0:4], v[4:8], v[8:12], [0, 0, 0, 1]]
    tri = inv(tr)

    def lidar(i):
        p = poses[i]
        return mul(mul(tri, [p[0:4], p[4:8], p[8:12], [0, 0, 0, 1]]), tr)

    et, er = [], []
    with open(loops) as f:
        for r in csv.DictReader(f):
            q, m = int(r["query_frame"]), int(r["match_frame"])
            gx, gy, gyaw = planar(mul(inv(lidar(m)), lidar(q)))
            ex, ey, eyaw = planar(quat_pose(*(float(r[k]) for k in ("x", "y", "z", "qx", "qy", "qz", "qw"))))
            et.append(math.hypot(ex - gx, ey - gy))
            d = (eyaw - gyaw + math.pi) % (2 * math.pi) - math.pi
            er.append(abs(math.degrees(d)))
    print(f"{len(et)} loops: planar error median {pct(et, .5):.3f} m {pct(er, .5):.2f} deg, "
          f"p95 {pct(et, .95):.3f} m {pct(er, .95):.2f} deg")


if __name__ == "__main__":
    main()
