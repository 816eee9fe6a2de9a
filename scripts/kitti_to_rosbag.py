#!/usr/bin/python3
"""Writes the scans of a KITTI-layout folder as a ROS 1 bag of sensor_msgs/PointCloud2 (x y z
intensity float32), one message per scan stamped with times.txt (python3-rosbag):

  scripts/kitti_to_rosbag.py KITTI_DIR OUT.bag [--topic /velodyne_points] [--compression none|bz2|lz4]

Messages are written one at a time; the bag is never held in memory.
"""
import argparse
import os

import genpy
import numpy as np
import rosbag
from sensor_msgs.msg import PointCloud2, PointField


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kitti")
    ap.add_argument("out")
    ap.add_argument("--topic", default="/velodyne_points")
    ap.add_argument("--compression", default="lz4", choices=["none", "bz2", "lz4"])
    a = ap.parse_args()
    velo = os.path.join(a.kitti, "velodyne")
    names = sorted(f for f in os.listdir(velo) if f.endswith(".bin"))
    times = [float(l) for l in open(os.path.join(a.kitti, "times.txt")) if l.strip()]
    with rosbag.Bag(a.out, "w", compression=a.compression) as bag:
        for k, name in enumerate(names):
            c = np.fromfile(os.path.join(velo, name), dtype="<f4").reshape(-1, 4)
            ns = int(round(times[int(name[:-4])] * 1e9))
            m = PointCloud2()
            m.header.stamp = genpy.Time(ns // 10**9, ns % 10**9)
            m.header.frame_id = "velodyne"
            m.height, m.width = 1, len(c)
            m.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                        for i, n in enumerate(("x", "y", "z", "intensity"))]
            m.point_step, m.row_step = 16, 16 * len(c)
            m.data = c.tobytes()
            m.is_dense = True
            bag.write(a.topic, m, t=m.header.stamp)
            if (k + 1) % 100 == 0:
                print("%d / %d scans" % (k + 1, len(names)), flush=True)


if __name__ == "__main__":
    main()
