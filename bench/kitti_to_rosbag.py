#!/usr/bin/python3
"""Writes the scans of a KITTI-layout folder as a ROS 1 bag (sensor_msgs/PointCloud2 on
/velodyne_points, x y z intensity float32, stamped from times.txt), one frame in memory at a time:

  kitti_to_rosbag.py KITTI_DIR OUT.bag [--compression none|bz2|lz4] [--frames N]

Used by bench/bag_streaming.sh to measure streaming over a large bag. Needs python3-rosbag and
python3-sensor-msgs (Debian)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "sources"))
import make_fixtures  # noqa: E402  (the PointCloud2 layout and bag writer of the tests)


def main():
    src, out = sys.argv[1], sys.argv[2]
    comp = sys.argv[sys.argv.index("--compression") + 1] if "--compression" in sys.argv else "lz4"
    velo = os.path.join(src, "velodyne")
    names = sorted(f for f in os.listdir(velo) if f.endswith(".bin"))
    if "--frames" in sys.argv:
        names = names[: int(sys.argv[sys.argv.index("--frames") + 1])]
    times = [l for l in open(os.path.join(src, "times.txt")).read().split("\n") if l.strip()]
    clouds = (np.fromfile(os.path.join(velo, f), dtype=np.float32).reshape(-1, 4) for f in names)
    make_fixtures.write_bag(out, clouds, [times[int(f[:-4])] for f in names], comp, imu=False)
    print("%s: %d frames (%s)" % (out, len(names), comp))


if __name__ == "__main__":
    main()
