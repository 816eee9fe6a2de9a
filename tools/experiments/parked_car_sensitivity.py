#!/usr/bin/env python3
"""How far a DSC model puts true revisits apart when only the parked cars differ.

Renders two stretches of one simulated drive that revisit each other (default: KITTI 06 frames
940-990 against 110-170, a street canyon where DSC misses true revisits), once with the world's
parked cars and once with none (`dsc simulate --parked-occupancy 0`), describes all four with
MODEL (`dsc describe`) and prints, for the pairs < 3 m apart, the mean L2 distance with and
without parked cars. A diagnosis on a test sequence: not for choosing models.

  tools/experiments/parked_car_sensitivity.py MODEL [SEQ_DIR] [A:B] [C:D] [--dsc build/apps/dsc/dsc]

SEQ_DIR defaults to ../shared/data/kitti/sequences/06; work files go to a temporary folder.
"""
import argparse
import math
import os
import struct
import subprocess
import sys
import tempfile


def read_dscd(path):
    b = open(path, "rb").read()
    if b[:4] != b"DSCD":
        sys.exit(f"{path}: not a descriptor file")
    name_len = struct.unpack_from("<I", b, 8)[0]
    o = 12 + name_len
    rows, cols = struct.unpack_from("<II", b, o)
    count = struct.unpack_from("<Q", b, o + 8)[0]
    o += 16
    out = {}
    for _ in range(count):
        frame = struct.unpack_from("<Q", b, o)[0]
        o += 8
        out[frame] = struct.unpack_from(f"<{rows * cols}f", b, o)
        o += 4 * rows * cols
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("seq", nargs="?", default="../shared/data/kitti/sequences/06")
    ap.add_argument("first", nargs="?", default="940:990")
    ap.add_argument("second", nargs="?", default="110:170")
    ap.add_argument("--dsc", default="build/apps/dsc/dsc")
    ap.add_argument("--seed", default="0")
    a = ap.parse_args()
    poses = []
    for line in open(os.path.join(a.seq, "poses.txt")):
        v = [float(x) for x in line.split()]
        poses.append((v[3], v[11]))
    ranges = [tuple(int(x) for x in r.split(":")) for r in (a.first, a.second)]
    with tempfile.TemporaryDirectory() as tmp:
        result = {}
        for occupancy in ("default", "0"):
            desc = []
            for lo, hi in ranges:
                folder = os.path.join(tmp, f"{occupancy}-{lo}")
                cmd = [a.dsc, "simulate", "--sequence", a.seq, "--frames", f"{lo}:{hi}", "--sim-seed", a.seed,
                       "--threads", "2", "--out", folder]
                if occupancy == "0":
                    cmd += ["--parked-occupancy", "0"]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                subprocess.run([a.dsc, "describe", "--model", a.model, "--input", folder, "--allow-sparse",
                                "--threads", "2", "--out", folder + ".dscd"], check=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
                d = read_dscd(folder + ".dscd")
                desc.append({lo + k: v for k, v in d.items()})
            dists = []
            for i, x in desc[0].items():
                for j, y in desc[1].items():
                    if math.hypot(poses[i][0] - poses[j][0], poses[i][1] - poses[j][1]) < 3.0:
                        dists.append(math.sqrt(sum((p - q) ** 2 for p, q in zip(x, y))))
            if not dists:
                sys.exit("no pair of the two stretches is < 3 m apart")
            result[occupancy] = (len(dists), sum(dists) / len(dists))
    n, with_cars = result["default"]
    _, without = result["0"]
    print(f"{n} pairs < 3 m: mean L2 {with_cars:.3f} with parked cars, {without:.3f} without")


if __name__ == "__main__":
    main()
