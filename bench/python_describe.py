#!/usr/bin/env python3
"""What the Python binding costs over C++: dsc.DSC().describe on one KITTI scan, against the same
C++ describe() timed inside the module with no Python in the loop, and the import time.

    PYTHONPATH=build/python python3 bench/python_describe.py [SCAN.bin] [--repeats 200]

SCAN defaults to KITTI 00 frame 0 of ../shared/data (124 668 points). Calls alternate between
the two ways so that machine load affects both alike; medians are printed.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scan", nargs="?", default=os.path.join(
        os.environ.get("DSC_SHARED_DATA", "../shared/data"), "kitti/sequences/00/velodyne/000000.bin"))
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()

    imports = []
    for _ in range(5):
        out = subprocess.run([sys.executable, "-c",
                              "import time; t = time.perf_counter(); import dsc; print(time.perf_counter() - t)"],
                             capture_output=True, text=True, check=True)
        imports.append(float(out.stdout))
    import dsc
    import numpy as np

    net = dsc.DSC()
    pts = dsc.read_kitti_bin(args.scan)
    pts64 = pts.astype(np.float64)
    py32, py64, cpp = [], [], []
    for _ in range(10):  # warm-up
        net.describe(pts)
    for _ in range(args.repeats):
        cpp += dsc._describe_seconds(net, pts, 1)
        t0 = time.perf_counter()
        net.describe(pts)
        py32.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        net.describe(pts64)
        py64.append(time.perf_counter() - t0)
    c, p, q = (statistics.median(x) * 1e3 for x in (cpp, py32, py64))
    print(f"scan {args.scan}: {pts.shape[0]} points, {args.repeats} calls each")
    print(f"C++ describe():               {c:.3f} ms (median)")
    print(f"dsc.DSC().describe, float32:  {p:.3f} ms  overhead {p - c:+.3f} ms ({100 * (p - c) / c:+.1f} %)")
    print(f"dsc.DSC().describe, float64:  {q:.3f} ms  overhead {q - c:+.3f} ms ({100 * (q - c) / c:+.1f} %)")
    print(f"import dsc: {statistics.median(imports) * 1e3:.0f} ms (median of 5 fresh interpreters)")


if __name__ == "__main__":
    main()
