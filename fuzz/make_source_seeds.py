#!/usr/bin/python3
"""Writes the seed corpus of the recording and ground-truth fuzz harnesses: small, valid files of
every layout the readers take, written by the same independent writers as the dsc_sources test
fixtures (tests/sources/make_fixtures.py: python3-rosbag, sqlite3, the MCAP and CDR writers of
the specifications). Deterministic (fixed seeds).

  make_source_seeds.py OUT_DIR   ->  OUT_DIR/{ply,pointcloud2,rosbag,mcap,ros2_db3,stamped_poses}/
"""
import io
import os
import shutil
import sqlite3
import struct
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "sources"))
import make_fixtures as fx  # noqa: E402
import mcap_bomb  # noqa: E402


def clouds(n_frames, n_points, seed):
    rng = np.random.RandomState(seed)
    out = []
    for _ in range(n_frames):
        c = rng.uniform(-20, 20, size=(n_points, 4)).astype(np.float32)
        c[:, 2] = rng.uniform(-1.7, 2, size=n_points)
        c[:, 3] = rng.uniform(0, 1, size=n_points)
        out.append(c)
    return out


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def ply_seeds(d, c):
    fx.write_ply_bin(os.path.join(d, "binary_le.ply"), c, "1317357645.123456")
    fx.write_ply_ascii(os.path.join(d, "ascii.ply"), c, "0.5")
    # Big endian, double x y z, uchar intensity, a face element (list property) before the vertices.
    head = ("ply\nformat binary_big_endian 1.0\ncomment made by make_source_seeds\nobj_info x\nelement face 1\n"
            "property list uchar int vertex_indices\nelement vertex %d\nproperty double x\nproperty double y\n"
            "property double z\nproperty uchar intensity\nproperty short ring\nend_header\n" % len(c))
    body = struct.pack(">B3i", 3, 0, 1, 2)
    for p in c:
        body += struct.pack(">dddBh", float(p[0]), float(p[1]), float(p[2]), int(p[3] * 255), 7)
    write(os.path.join(d, "big_endian_faces.ply"), head.encode() + body)
    # Integer coordinates and reflectance, one NaN vertex (dropped), trailing bytes.
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty int x\nproperty int y\nproperty int z\n"
            "property ushort reflectance\nend_header\n")
    body = struct.pack("<iiiH", 1, 2, 3, 4) + struct.pack("<iiiH", -5, 6, -7, 65535) + struct.pack("<iiiH", 0, 0, 0, 0)
    write(os.path.join(d, "int_fields.ply"), head.encode() + body + b"trailing")
    write(os.path.join(d, "ascii_nan.ply"), b"ply\r\nformat ascii 1.0\r\nelement vertex 2\r\nproperty float x\r\n"
          b"property float y\r\nproperty float z\r\nend_header\r\nnan 1 2\r\n1e3 -2.5e-3 +7\r\n")


LAYOUTS = [fx.layout_plain, fx.layout_float64_padded, fx.layout_big_endian, fx.layout_organised_nan, fx.layout_no_z]


def ros1_bytes(lay, t):
    b = io.BytesIO()
    fx.ros1_msg(lay, t).serialize(b)
    return b.getvalue()


def pointcloud2_seeds(d, c):
    for lay in LAYOUTS:
        name = lay.__name__[len("layout_"):]
        write(os.path.join(d, "ros1_%s.msg" % name), ros1_bytes(lay(c), "1317357645.5"))
        write(os.path.join(d, "cdr_le_%s.msg" % name), fx.cdr_msg(lay(c), "1317357645.5"))
        write(os.path.join(d, "cdr_be_%s.msg" % name), fx.cdr_msg(lay(c), "1317357645.5", big=True))
    write(os.path.join(d, "cdr_livox_custom.msg"), fx.cdr_livox(c, "1317357645.5"))  # the same harness decodes CustomMsg


def bag_seeds(d, cs, times):
    for comp in ("none", "bz2", "lz4"):
        fx.write_bag(os.path.join(d, "plain_%s.bag" % comp), cs, times, comp)
    fx.write_bag(os.path.join(d, "odd_layouts.bag"), cs, times, "none",
                 layouts=[fx.layout_float64_padded, fx.layout_big_endian, fx.layout_organised_nan])
    fx.write_bag(os.path.join(d, "two_topics.bag"), cs[:1], times[:1], topics=("/a", "/b"), imu=False)
    fx.write_bag(os.path.join(d, "no_z.bag"), cs[:1], times[:1], layouts=[fx.layout_no_z], imu=False)
    # The lz4 bag with its first chunk's `size` field claiming 600 MiB: above the chunk limit.
    bomb = bytearray(open(os.path.join(d, "plain_lz4.bag"), "rb").read())
    at = bomb.index(b"\x09\x00\x00\x00size=") + 9
    bomb[at:at + 4] = struct.pack("<I", 600 << 20)
    write(os.path.join(d, "chunk_claims_600mib_lz4.bag"), bytes(bomb))
    fx.write_livox_bag(os.path.join(d, "livox_custom.bag"), "livox_ros_driver2", cs, times)


def cdr_messages(cs, times):
    msgs = []
    for i, (c, t) in enumerate(zip(cs, times)):
        msgs.append(("/points", "sensor_msgs/msg/PointCloud2", fx.ns_of(t), fx.cdr_msg(LAYOUTS[i % 4](c), t, big=(i == 1))))
        msgs.append(("/imu", "sensor_msgs/msg/Imu", fx.ns_of(t) + 1, b"\x00\x01\x00\x00"))
    return msgs


def mcap_seeds(d, cs, times):
    mm = [(topic, ns, data) for topic, _, ns, data in cdr_messages(cs, times)]
    for comp in ("none", "lz4", "zstd"):
        fx.write_mcap(os.path.join(d, "%s.mcap" % comp), mm, comp)
    mcap_bomb.write_zstd_bomb_mcap(os.path.join(d, "bomb_zstd.mcap"))  # 1.5 GiB of zeros in 49 KB
    livox = [("/points", fx.ns_of(t), fx.cdr_livox(c, t)) for c, t in zip(cs, times)]
    fx.write_mcap(os.path.join(d, "livox_custom.mcap"), livox, "none", cloud_type="livox_ros_driver2/msg/CustomMsg")


def db3_seeds(d, cs, times):
    def small_db3(path, msgs):
        fx.write_db3(path, msgs)
        db = sqlite3.connect(path)
        db.execute("PRAGMA page_size = 512")  # the smallest pages: a seed of a few KB
        db.execute("VACUUM")
        db.close()

    small_db3(os.path.join(d, "bag.db3"), cdr_messages(cs, times))
    small_db3(os.path.join(d, "no_z.db3"), [("/points", "sensor_msgs/msg/PointCloud2", 5,
                                             fx.cdr_msg(fx.layout_no_z(cs[0]), times[0]))])
    # Compressed by message (each row a zstd frame, with and without its size), and Livox CustomMsg.
    small_db3(os.path.join(d, "zstd_messages.db3"),
              [(topic, typ, ns, fx.zstd_compress(data, streamed=(i % 2 == 1)))
               for i, (topic, typ, ns, data) in enumerate(cdr_messages(cs, times))])
    small_db3(os.path.join(d, "livox_custom.db3"), [("/points", "livox_ros_driver2/msg/CustomMsg", fx.ns_of(t), fx.cdr_livox(c, t))
                                                    for c, t in zip(cs, times)])


def pose_seeds(d):
    rng = np.random.RandomState(7)
    tum = ["# timestamp x y z qx qy qz qw"]
    mulran = ["timestamp,r11,r12,r13,x,r21,r22,r23,y,r31,r32,r33,z"]
    nclt = []
    for i in range(5):
        t = 1561000000.0 + 0.1 * i
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        tum.append("%.9f %.6f %.6f %.6f %.9f %.9f %.9f %.9f" % ((t,) + tuple(rng.normal(size=3) * 10) + tuple(q)))
        c, s = np.cos(0.1 * i), np.sin(0.1 * i)
        R = [c, -s, 0, s, c, 0, 0, 0, 1]
        mulran.append("%d,%s" % (int(t * 1e9), ",".join("%.9g" % v for v in
                                                       R[0:3] + [i * 1.5] + R[3:6] + [-2.0 * i] + R[6:9] + [0.25])))
        row = [int(t * 1e6)] + list(rng.normal(size=3) * 50) + list(rng.uniform(-3.1, 3.1, size=3))
        nclt.append(",".join("%d" % row[0] if k == 0 else "%.9g" % v for k, v in enumerate(row)))
    nclt.insert(2, "1326030975726043,nan,nan,nan,nan,nan,nan")
    write(os.path.join(d, "tum.txt"), ("\n".join(tum) + "\n").encode())
    write(os.path.join(d, "mulran_global_pose.csv"), ("\r\n".join(mulran) + "\r\n").encode())
    write(os.path.join(d, "nclt_groundtruth.csv"), ("\n".join(nclt) + "\n").encode())
    write(os.path.join(d, "tum_tabs_comments.txt"), b"% comment\n\n1.0\t0 0 0\t0 0 0 1\n  # more\n2.5,1,2,3,+0,-0.7071068,0,0.7071068\n")


def main():
    out = sys.argv[1]
    dirs = {}
    for name in ("ply", "pointcloud2", "rosbag", "mcap", "ros2_db3", "stamped_poses"):
        dirs[name] = os.path.join(out, name)
        shutil.rmtree(dirs[name], ignore_errors=True)  # written afresh (sqlite3 would add to an old .db3)
        os.makedirs(dirs[name])
    cs = clouds(3, 6, 1)
    times = ["1317357645.100000", "1317357645.203712", "1317357645.307424"]
    ply_seeds(dirs["ply"], cs[0])
    pointcloud2_seeds(dirs["pointcloud2"], cs[0])
    bag_seeds(dirs["rosbag"], cs, times)
    mcap_seeds(dirs["mcap"], cs, times)
    db3_seeds(dirs["ros2_db3"], cs, times)
    pose_seeds(dirs["stamped_poses"])
    n = sum(len(os.listdir(d)) for d in dirs.values())
    print("%d source seeds written to %s" % (n, out))


if __name__ == "__main__":
    main()
