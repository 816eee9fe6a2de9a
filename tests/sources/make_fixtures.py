#!/usr/bin/python3
"""Writes the recordings the dsc_sources tests read, all holding the frames of one KITTI-layout
folder (real scans from the shared data, or simulated ones):

  make_fixtures.py KITTI_DIR OUT [--frames N]

OUT/kitti/          the reference: velodyne/%06d.bin, poses.txt, times.txt, calib.txt
OUT/pcd/            binary PCD + times.txt
OUT/ply_bin/        binary little-endian PLY named frame_<5 i>.ply (natural order), header timestamps
OUT/ply_ascii/      ascii PLY (double x y z, float intensity), header timestamps
OUT/names_ns/       KITTI .bin named by nanosecond timestamps
OUT/bag_{none,bz2,lz4}.bag  ROS 1 bags written by python3-rosbag: /velodyne_points + an /imu topic
OUT/bag_odd.bag     the same frames in odd PointCloud2 layouts (float64 + padding, big endian,
                    organised 2 x N with NaN points, per message)
OUT/bag_two.bag     two PointCloud2 topics;  OUT/bag_noz.bag  a cloud without z
OUT/ros2.db3, OUT/ros2_dir/{metadata.yaml, ros2_dir_0.db3, ros2_dir_1.db3}  ROS 2 sqlite3 bags (CDR;
                    the folder form split in two files, one message big-endian CDR)
OUT/ros2_zstd_file/  the ROS 2 folder bag compressed by file as `ros2 bag record --compression-mode file
                    --compression-format zstd` writes it: metadata.yaml (compression_format: zstd,
                    compression_mode: FILE), NAME_0.db3.zstd (a frame with its size),
                    NAME_1.db3.zstd (streamed: no size in the frame header)
OUT/ros2_zstd_message/  compressed by message (compression_mode: MESSAGE): every row's data a zstd
                    frame of its CDR bytes (with the size, or streamed without it, alternately)
OUT/mcap_zstd_file/, OUT/mcap_zstd_message/  the same two with MCAP storage (NAME_k.mcap.zstd;
                    message records holding zstd frames)
OUT/{none,lz4,zstd}.mcap  MCAP with the same messages (chunked where compressed)
OUT/livox_kitti/    the same frames with the intensity a Livox LiDAR gives (reflectivity 0..255)
OUT/livox.bag, OUT/livox2.bag  ROS 1 bags of livox_ros_driver/CustomMsg and livox_ros_driver2/
                    CustomMsg on /livox/lidar (+ /livox/imu), serialised by genpy from the .msg
                    definition; OUT/livox.db3, OUT/livox.mcap  livox_ros_driver2/msg/CustomMsg in CDR
OUT/tum.txt         the KITTI ground truth as TUM LiDAR poses (z up), times of times.txt
"""
import math
import os
import shutil
import sqlite3
import struct
import sys

import numpy as np

KITTI_TR_AXES = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]], dtype=float)


def read_kitti(d, n):
    velo = os.path.join(d, "velodyne")
    names = sorted(f for f in os.listdir(velo) if f.endswith(".bin"))[:n]
    clouds = [np.fromfile(os.path.join(velo, f), dtype=np.float32).reshape(-1, 4) for f in names]
    idx = [int(f[:-4]) for f in names]
    poses = [l for l in open(os.path.join(d, "poses.txt")).read().split("\n") if l.strip()]
    times = [l for l in open(os.path.join(d, "times.txt")).read().split("\n") if l.strip()]
    calib = os.path.join(d, "calib.txt")
    return clouds, [poses[i] for i in idx], [times[i] for i in idx], calib if os.path.exists(calib) else None


def write_kitti(out, clouds, poses, times, calib):
    os.makedirs(os.path.join(out, "velodyne"))
    for i, c in enumerate(clouds):
        c.astype(np.float32).tofile(os.path.join(out, "velodyne", "%06d.bin" % i))
    open(os.path.join(out, "poses.txt"), "w").write("\n".join(poses) + "\n")
    open(os.path.join(out, "times.txt"), "w").write("\n".join(times) + "\n")
    if calib:
        shutil.copy(calib, os.path.join(out, "calib.txt"))


def write_pcd(path, c):
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
            "WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA binary\n" % (len(c), len(c)))
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(c.astype("<f4").tobytes())


def write_ply_bin(path, c, t):
    head = ("ply\nformat binary_little_endian 1.0\ncomment timestamp %s\nelement vertex %d\nproperty float x\n"
            "property float y\nproperty float z\nproperty float intensity\nend_header\n" % (t, len(c)))
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(c.astype("<f4").tobytes())


def write_ply_ascii(path, c, t):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment timestamp %s\nelement vertex %d\nproperty double x\nproperty double y\n"
                "property double z\nproperty float intensity\nend_header\n" % (t, len(c)))
        for p in c:
            f.write("%.9g %.9g %.9g %.9g\n" % tuple(float(v) for v in p))


def stamp(t):
    ns = int(round(float(t) * 1e9))
    return ns // 1000000000, ns % 1000000000


# ---------------------------------------------------------------- PointCloud2 layouts
FLOAT32, FLOAT64, UINT8 = 7, 8, 2


def layout_plain(c):
    """x y z intensity float32, point_step 16, little endian, 1 x N."""
    return dict(height=1, width=len(c), big=False, step=16,
                fields=[("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32)],
                data=c.astype("<f4").tobytes())


def layout_float64_padded(c):
    """float64 x y z, float32 intensity at 28, point_step 40 (4 + 8 bytes of padding)."""
    rec = np.zeros(len(c), dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("pad", "V4"), ("i", "<f4"), ("pad2", "V8")])
    for k, n in enumerate("xyz"):
        rec[n] = c[:, k].astype(np.float64)
    rec["i"] = c[:, 3]
    assert rec.dtype.itemsize == 40
    return dict(height=1, width=len(c), big=False, step=40,
                fields=[("x", 0, FLOAT64), ("y", 8, FLOAT64), ("z", 16, FLOAT64), ("intensity", 28, FLOAT32)],
                data=rec.tobytes())


def layout_big_endian(c):
    """x y z intensity float32 big endian, intensity first, point_step 20 (ring byte + padding)."""
    rec = np.zeros(len(c), dtype=[("i", ">f4"), ("x", ">f4"), ("y", ">f4"), ("z", ">f4"), ("ring", "u1"), ("pad", "V3")])
    rec["i"], rec["x"], rec["y"], rec["z"] = c[:, 3], c[:, 0], c[:, 1], c[:, 2]
    return dict(height=1, width=len(c), big=True, step=20,
                fields=[("intensity", 0, FLOAT32), ("x", 4, FLOAT32), ("y", 8, FLOAT32), ("z", 12, FLOAT32),
                        ("ring", 16, UINT8)],
                data=rec.tobytes())


def layout_organised_nan(c):
    """2 rows, NaN points interleaved (every third cell), row_step padded by 16 bytes."""
    cells = []
    k = 0
    nan = np.array([np.nan, np.nan, np.nan, 0], dtype=np.float32)
    while k < len(c):
        if len(cells) % 3 == 2:
            cells.append(nan)
        else:
            cells.append(c[k])
            k += 1
    if len(cells) % 2:
        cells.append(nan)
    grid = np.array(cells, dtype=np.float32).reshape(2, -1, 4)
    width = grid.shape[1]
    rows = b"".join(grid[r].astype("<f4").tobytes() + b"\0" * 16 for r in range(2))
    return dict(height=2, width=width, big=False, step=16, row_step=16 * width + 16,
                fields=[("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32)],
                data=rows, dense=False)


def layout_no_z(c):
    return dict(height=1, width=len(c), big=False, step=16,
                fields=[("x", 0, FLOAT32), ("y", 4, FLOAT32), ("intensity", 12, FLOAT32)],
                data=c.astype("<f4").tobytes())


# ---------------------------------------------------------------- ROS 1
def ros1_msg(lay, t):
    from sensor_msgs.msg import PointCloud2, PointField
    import genpy
    m = PointCloud2()
    m.header.stamp = genpy.Time(*stamp(t))
    m.header.frame_id = "velodyne"
    m.height, m.width = lay["height"], lay["width"]
    m.fields = [PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in lay["fields"]]
    m.is_bigendian = lay["big"]
    m.point_step = lay["step"]
    m.row_step = lay.get("row_step", lay["step"] * lay["width"])
    m.data = lay["data"]
    m.is_dense = lay.get("dense", True)
    return m


def write_bag(path, clouds, times, compression="none", layouts=None, topics=("/velodyne_points",), imu=True):
    import genpy
    import rosbag
    from sensor_msgs.msg import Imu
    layouts = layouts or [layout_plain]
    with rosbag.Bag(path, "w", compression=compression) as bag:
        for i, (c, t) in enumerate(zip(clouds, times)):
            lay = layouts[i % len(layouts)](c)
            for topic in topics:
                bag.write(topic, ros1_msg(lay, t), t=genpy.Time(*stamp(t)))
            if imu:
                m = Imu()
                m.header.stamp = genpy.Time(*stamp(t))
                bag.write("/imu", m, t=genpy.Time(*stamp(t)))


# ---------------------------------------------------------------- ROS 2 CDR
class Cdr:
    def __init__(self, big=False):
        self.e = ">" if big else "<"
        self.b = bytearray(b"\x00\x00\x00\x00" if big else b"\x00\x01\x00\x00")

    def align(self, n):
        while (len(self.b) - 4) % n:
            self.b.append(0)

    def put(self, fmt, v):
        n = struct.calcsize(fmt)
        self.align(n)
        self.b += struct.pack(self.e + fmt, v)

    def string(self, s):
        self.put("I", len(s) + 1)
        self.b += s.encode() + b"\0"


def cdr_msg(lay, t, big=False):
    w = Cdr(big)
    sec, nsec = stamp(t)
    w.put("i", sec)
    w.put("I", nsec)
    w.string("velodyne")
    w.put("I", lay["height"])
    w.put("I", lay["width"])
    w.put("I", len(lay["fields"]))
    for n, o, d in lay["fields"]:
        w.string(n)
        w.put("I", o)
        w.put("B", d)
        w.put("I", 1)
    w.put("B", 1 if lay["big"] else 0)
    w.put("I", lay["step"])
    w.put("I", lay.get("row_step", lay["step"] * lay["width"]))
    w.put("I", len(lay["data"]))
    w.b += lay["data"]
    w.put("B", 1 if lay.get("dense", True) else 0)
    return bytes(w.b)


def write_db3(path, msgs):
    """msgs: list of (topic, type, ns, bytes)."""
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL)")
    db.execute("CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
               "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL)")
    db.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
               "data BLOB NOT NULL)")
    ids = {}
    for topic, typ, ns, data in msgs:
        if topic not in ids:
            ids[topic] = len(ids) + 1
            db.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')", (ids[topic], topic, typ))
        db.execute("INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)", (ids[topic], ns, data))
    db.commit()
    db.close()


def zstd_compress(data, streamed):
    """A zstd frame with its content size in the header, or (streamed) without."""
    import zstandard
    c = zstandard.ZstdCompressor(level=1)
    if not streamed:
        return c.compress(data)
    o = c.compressobj()
    return o.compress(data) + o.flush()


def ros2_metadata(path, files, mode, count, storage="sqlite3"):
    """rosbag2's metadata.yaml (version 5) with its compression fields."""
    lines = ["rosbag2_bagfile_information:", "  version: 5", "  storage_identifier: %s" % storage,
             "  duration:", "    nanoseconds: 0", "  starting_time:", "    nanoseconds_since_epoch: 0",
             "  message_count: %d" % count, "  topics_with_message_count: []",
             "  compression_format: zstd", "  compression_mode: %s" % mode, "  relative_file_paths:"]
    lines += ["    - %s" % f for f in files]
    open(path, "w").write("\n".join(lines) + "\n")


def write_ros2_zstd(out, msgs):
    """The folder bag of ros2_dir compressed by file and by message (rosbag2's layouts)."""
    name = "ros2_zstd_file"
    d = os.path.join(out, name)
    os.makedirs(d)
    halves = [msgs[: len(msgs) // 2], msgs[len(msgs) // 2:]]
    files = []
    for k, part in enumerate(halves):
        plain = os.path.join(d, "%s_%d.db3" % (name, k))
        write_db3(plain, part)
        data = open(plain, "rb").read()
        os.remove(plain)
        files.append("%s_%d.db3.zstd" % (name, k))
        open(os.path.join(d, files[-1]), "wb").write(zstd_compress(data, streamed=(k == 1)))
    ros2_metadata(os.path.join(d, "metadata.yaml"), files, "FILE", len(msgs))
    name = "ros2_zstd_message"
    d = os.path.join(out, name)
    os.makedirs(d)
    comp = [(topic, typ, ns, zstd_compress(data, streamed=(i % 2 == 1))) for i, (topic, typ, ns, data) in enumerate(msgs)]
    write_db3(os.path.join(d, "%s_0.db3" % name), comp)
    ros2_metadata(os.path.join(d, "metadata.yaml"), ["%s_0.db3" % name], "MESSAGE", len(msgs))
    # The same with MCAP storage: by file (NAME_k.mcap.zstd), by message (records of zstd frames).
    name = "mcap_zstd_file"
    d = os.path.join(out, name)
    os.makedirs(d)
    files = []
    for k, part in enumerate(halves):
        plain = os.path.join(d, "%s_%d.mcap" % (name, k))
        write_mcap(plain, [(topic, ns, data) for topic, _, ns, data in part], "none")
        data = open(plain, "rb").read()
        os.remove(plain)
        files.append("%s_%d.mcap.zstd" % (name, k))
        open(os.path.join(d, files[-1]), "wb").write(zstd_compress(data, streamed=(k == 1)))
    ros2_metadata(os.path.join(d, "metadata.yaml"), files, "FILE", len(msgs), storage="mcap")
    name = "mcap_zstd_message"
    d = os.path.join(out, name)
    os.makedirs(d)
    write_mcap(os.path.join(d, "%s_0.mcap" % name), [(topic, ns, data) for topic, _, ns, data in comp], "none")
    ros2_metadata(os.path.join(d, "metadata.yaml"), ["%s_0.mcap" % name], "MESSAGE", len(msgs), storage="mcap")


def ns_of(t):
    s, n = stamp(t)
    return s * 1000000000 + n


# ---------------------------------------------------------------- MCAP
def mcap_record(op, content):
    return struct.pack("<BQ", op, len(content)) + content


def mstr(s):
    b = s.encode()
    return struct.pack("<I", len(b)) + b


def write_mcap(path, msgs, compression, cloud_type="sensor_msgs/msg/PointCloud2"):
    """msgs: list of (topic, ns, bytes); one schema, channel 1 = the LiDAR topic /points, 2 = an Imu topic."""
    import lz4.frame
    import zstandard
    schema = mcap_record(0x03, struct.pack("<H", 1) + mstr(cloud_type) + mstr("ros2msg") +
                         mstr("# definition omitted"))
    schema2 = mcap_record(0x03, struct.pack("<H", 2) + mstr("sensor_msgs/msg/Imu") + mstr("ros2msg") + mstr(""))
    chans = {"/points": 1, "/imu": 2}
    chan = b"".join(mcap_record(0x04, struct.pack("<HH", cid, cid) + mstr(t) + mstr("cdr") + struct.pack("<I", 0))
                    for t, cid in chans.items())
    body = b""
    for seq, (topic, ns, data) in enumerate(msgs):
        body += mcap_record(0x05, struct.pack("<HIQQ", chans[topic], seq, ns, ns) + data)
    out = b"\x89MCAP0\r\n" + mcap_record(0x01, mstr("ros2") + mstr("dsc-test"))
    if compression == "none":
        out += schema + schema2 + chan + body
    else:
        # Two chunks; the schemas and channels live inside the first.
        half = len(msgs) // 2
        parts = [schema + schema2 + chan, b""]
        for seq, (topic, ns, data) in enumerate(msgs):
            parts[0 if seq < half else 1] += mcap_record(0x05, struct.pack("<HIQQ", chans[topic], seq, ns, ns) + data)
        for p in parts:
            comp = lz4.frame.compress(p) if compression == "lz4" else zstandard.ZstdCompressor().compress(p)
            out += mcap_record(0x06, struct.pack("<QQQI", msgs[0][1], msgs[-1][1], len(p), 0) + mstr(compression) +
                               struct.pack("<Q", len(comp)) + comp)
    out += mcap_record(0x0F, struct.pack("<I", 0))
    out += mcap_record(0x02, struct.pack("<QQI", 0, 0, 0)) + b"\x89MCAP0\r\n"
    open(path, "wb").write(out)


# ---------------------------------------------------------------- Livox CustomMsg
LIVOX_MSG = """Header header
uint64 timebase
uint32 point_num
uint8 lidar_id
uint8[3] rsvd
CustomPoint[] points
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
================================================================================
MSG: %s/CustomPoint
uint32 offset_time
float32 x
float32 y
float32 z
uint8 reflectivity
uint8 tag
uint8 line
"""


def reflectivity(c):
    """The uint8 reflectivity a Livox point carries, from the cloud's intensity."""
    return np.clip(np.round(c[:, 3] * 255), 0, 255).astype(np.uint8)


def livox_extras(n):
    """Hand-made per-point fields: offset_time (ns after timebase), tag, line."""
    k = np.arange(n, dtype=np.uint64)
    return (k * 1000 % 100000000).astype(np.uint32), (k % 4).astype(np.uint8), (k % 6).astype(np.uint8)


def write_livox_bag(path, pkg, clouds, times):
    """ROS 1 bag of pkg/CustomMsg on /livox/lidar (+ /livox/imu), serialised by genpy's classes
    generated from the message definition."""
    import genpy
    import genpy.dynamic
    import rosbag
    from sensor_msgs.msg import Imu
    types = genpy.dynamic.generate_dynamic(pkg + "/CustomMsg", LIVOX_MSG % pkg)
    Msg, Pt = types[pkg + "/CustomMsg"], types[pkg + "/CustomPoint"]
    with rosbag.Bag(path, "w") as bag:
        for c, t in zip(clouds, times):
            off, tag, line = livox_extras(len(c))
            refl = reflectivity(c)
            m = Msg()
            m.header.stamp = genpy.Time(*stamp(t))
            m.header.frame_id = "livox_frame"
            m.timebase = ns_of(t)
            m.point_num = len(c)
            m.lidar_id = 1
            m.rsvd = [0, 0, 0]
            m.points = [Pt(offset_time=int(off[k]), x=float(c[k, 0]), y=float(c[k, 1]), z=float(c[k, 2]),
                           reflectivity=int(refl[k]), tag=int(tag[k]), line=int(line[k])) for k in range(len(c))]
            bag.write("/livox/lidar", m, t=genpy.Time(*stamp(t)))
            imu = Imu()
            imu.header.stamp = genpy.Time(*stamp(t))
            bag.write("/livox/imu", imu, t=genpy.Time(*stamp(t)))


def cdr_livox(c, t):
    """livox_ros_driver2/msg/CustomMsg in CDR (little endian), field by field per its definition."""
    w = Cdr()
    sec, nsec = stamp(t)
    w.put("i", sec)
    w.put("I", nsec)
    w.string("livox_frame")
    w.put("Q", ns_of(t))
    w.put("I", len(c))
    w.put("B", 1)
    for _ in range(3):
        w.put("B", 0)
    w.put("I", len(c))
    off, tag, line = livox_extras(len(c))
    refl = reflectivity(c)
    for k in range(len(c)):
        w.put("I", int(off[k]))
        for v in c[k, :3]:
            w.put("f", float(v))
        w.put("B", int(refl[k]))
        w.put("B", int(tag[k]))
        w.put("B", int(line[k]))
    return bytes(w.b)


def write_livox(out, clouds, poses, times, calib):
    ref = [np.concatenate([c[:, :3], reflectivity(c)[:, None].astype(np.float32)], axis=1) for c in clouds]
    write_kitti(os.path.join(out, "livox_kitti"), ref, poses, times, calib)
    write_livox_bag(os.path.join(out, "livox.bag"), "livox_ros_driver", clouds, times)
    write_livox_bag(os.path.join(out, "livox2.bag"), "livox_ros_driver2", clouds, times)
    msgs = []
    for c, t in zip(clouds, times):
        msgs.append(("/points", "livox_ros_driver2/msg/CustomMsg", ns_of(t), cdr_livox(c, t)))
        msgs.append(("/imu", "sensor_msgs/msg/Imu", ns_of(t) + 1, b"\x00\x01\x00\x00"))
    write_db3(os.path.join(out, "livox.db3"), msgs)
    write_mcap(os.path.join(out, "livox.mcap"), [(topic, ns, data) for topic, _, ns, data in msgs], "zstd",
               cloud_type="livox_ros_driver2/msg/CustomMsg")


# ---------------------------------------------------------------- TUM
def quaternion(R):
    """w x y z of a rotation matrix (Shepperd: from the largest diagonal term, well conditioned)."""
    t = np.trace(R)
    if t > max(R[0, 0], R[1, 1], R[2, 2]):
        w = math.sqrt(1 + t) / 2
        return w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    q = [0.0, 0.0, 0.0]
    q[i] = math.sqrt(1 + R[i, i] - R[j, j] - R[k, k]) / 2
    q[j] = (R[j, i] + R[i, j]) / (4 * q[i])
    q[k] = (R[k, i] + R[i, k]) / (4 * q[i])
    return (R[k, j] - R[j, k]) / (4 * q[i]), q[0], q[1], q[2]


def write_tum(path, poses, times, calib):
    tr = np.eye(4)
    if calib:
        for line in open(calib):
            if line.startswith("Tr:"):
                tr[:3, :] = np.array([float(v) for v in line.split()[1:13]]).reshape(3, 4)
    with open(path, "w") as f:
        f.write("# timestamp x y z qx qy qz qw (LiDAR poses)\n")
        for p, t in zip(poses, times):
            P = np.eye(4)
            P[:3, :] = np.array([float(v) for v in p.split()]).reshape(3, 4)
            L = np.linalg.inv(tr) @ P @ tr
            w, x, y, z = quaternion(L[:3, :3])
            f.write("%s %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n" % (t, L[0, 3], L[1, 3], L[2, 3], x, y, z, w))


def main():
    src, out = sys.argv[1], sys.argv[2]
    n = int(sys.argv[sys.argv.index("--frames") + 1]) if "--frames" in sys.argv else 6
    clouds, poses, times, calib = read_kitti(src, n)
    if os.path.exists(out):
        shutil.rmtree(out)
    os.makedirs(out)
    write_kitti(os.path.join(out, "kitti"), clouds, poses, times, calib)
    for d in ("pcd", "ply_bin", "ply_ascii", "names_ns"):
        os.makedirs(os.path.join(out, d))
    open(os.path.join(out, "pcd", "times.txt"), "w").write("\n".join(times) + "\n")
    for i, (c, t) in enumerate(zip(clouds, times)):
        write_pcd(os.path.join(out, "pcd", "%06d.pcd" % i), c)
        write_ply_bin(os.path.join(out, "ply_bin", "frame_%d.ply" % (5 * i)), c, t)
        write_ply_ascii(os.path.join(out, "ply_ascii", "%d.ply" % i), c, t)
        c.astype(np.float32).tofile(os.path.join(out, "names_ns", "%d.bin" % (1500000000 * 10**9 + ns_of(t))))
    for comp in ("none", "bz2", "lz4"):
        write_bag(os.path.join(out, "bag_%s.bag" % comp), clouds, times, comp)
    write_bag(os.path.join(out, "bag_odd.bag"), clouds, times, "lz4",
              layouts=[layout_float64_padded, layout_big_endian, layout_organised_nan])
    write_bag(os.path.join(out, "bag_two.bag"), clouds[:2], times[:2], topics=("/a", "/b"))
    write_bag(os.path.join(out, "bag_noz.bag"), clouds[:1], times[:1], layouts=[layout_no_z])

    lay = [layout_plain, layout_float64_padded, layout_big_endian, layout_organised_nan]
    msgs = []
    for i, (c, t) in enumerate(zip(clouds, times)):
        msgs.append(("/points", "sensor_msgs/msg/PointCloud2", ns_of(t), cdr_msg(lay[i % 4](c), t, big=(i == 1))))
        msgs.append(("/imu", "sensor_msgs/msg/Imu", ns_of(t) + 1, b"\x00\x01\x00\x00"))
    write_db3(os.path.join(out, "ros2.db3"), msgs)
    d = os.path.join(out, "ros2_dir")
    os.makedirs(d)
    open(os.path.join(d, "metadata.yaml"), "w").write("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n")
    write_db3(os.path.join(d, "ros2_dir_0.db3"), msgs[: len(msgs) // 2])
    write_db3(os.path.join(d, "ros2_dir_1.db3"), msgs[len(msgs) // 2:])
    write_ros2_zstd(out, msgs)
    write_db3(os.path.join(out, "ros2_noz.db3"), [("/points", "sensor_msgs/msg/PointCloud2", 1, cdr_msg(layout_no_z(clouds[0]), times[0]))])
    mm = [(topic, ns, data) for topic, _, ns, data in msgs]
    for comp in ("none", "lz4", "zstd"):
        write_mcap(os.path.join(out, "%s.mcap" % comp), mm, comp)
    write_livox(out, clouds, poses, times, calib)
    write_tum(os.path.join(out, "tum.txt"), poses, times, calib)


if __name__ == "__main__":
    main()
