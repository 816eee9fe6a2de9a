#!/usr/bin/env python3
"""An independent reader of a 3-D g2o file: every edge's chi2 as g2o computes it.

g2o's EDGE_SE3:QUAT (types_slam3d/edge_se3.cpp) reads "from to x y z qx qy qz qw" and the upper
triangle of the 6x6 information row by row; its error is toVectorMQT(Z^-1 * X_from^-1 * X_to):
the translation and the vector part of the unit quaternion taken with w >= 0. chi2 = e' Omega e.
"FIX id ..." holds vertices constant.

Prints "FIX id" for each fixed vertex, then "EDGE from to chi2" per edge, in file order.
"""
import sys

import numpy as np


def rotation(qx, qy, qz, qw):
    q = np.array([qw, qx, qy, qz], dtype=float)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_vector(R):
    """(qx, qy, qz) of the unit quaternion of R with w >= 0 (g2o's toCompactQuaternion).

    Shepperd's method: the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2 first, the others from the
    off-diagonal sums and differences, so no small component comes out of a square root."""
    t = np.trace(R)
    d = [t, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(d))
    if k == 0:
        s = 2 * np.sqrt(1 + t)
        w, x, y, z = s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif k == 1:
        s = 2 * np.sqrt(1 + 2 * R[0, 0] - t)
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif k == 2:
        s = 2 * np.sqrt(1 + 2 * R[1, 1] - t)
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2 * np.sqrt(1 + 2 * R[2, 2] - t)
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4
    q = np.array([x, y, z]) / np.linalg.norm([w, x, y, z])
    return -q if w < 0 else q


def pose(v):
    T = np.eye(4)
    T[:3, :3] = rotation(*v[3:7])
    T[:3, 3] = v[:3]
    return T


def main(path):
    vertices, fixed, edges = {}, [], []
    with open(path) as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0].startswith("#"):
                continue
            if tok[0] == "VERTEX_SE3:QUAT":
                vertices[int(tok[1])] = pose([float(t) for t in tok[2:9]])
            elif tok[0] == "FIX":
                fixed += [int(t) for t in tok[1:]]
            elif tok[0] == "EDGE_SE3:QUAT":
                a, b = int(tok[1]), int(tok[2])
                values = [float(t) for t in tok[3:]]
                if len(values) != 7 + 21:
                    raise SystemExit(f"{path}: an EDGE_SE3:QUAT with {len(values)} values")
                omega = np.zeros((6, 6))
                omega[np.triu_indices(6)] = values[7:]
                omega = omega + np.triu(omega, 1).T
                edges.append((a, b, pose(values[:7]), omega))
            else:
                raise SystemExit(f"{path}: unknown record {tok[0]}")
    for i in fixed:
        print("FIX", i)
    for a, b, Z, omega in edges:
        delta = np.linalg.inv(Z) @ np.linalg.inv(vertices[a]) @ vertices[b]
        e = np.concatenate([delta[:3, 3], quaternion_vector(delta[:3, :3])])
        print("EDGE", a, b, repr(float(e @ omega @ e)))


if __name__ == "__main__":
    main(sys.argv[1])
