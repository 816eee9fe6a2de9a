#!/usr/bin/env python3
"""Online loop closure over a KITTI-layout folder with the shipped DSC model.

    python3 examples/python/loop_closure.py RECORDING [--threshold 0.71] [--exclude-seconds 30] [--verify]

Prints the reported loop closures as CSV (query_frame,match_frame,distance) and, where the
recording has poses, their precision and recall on stderr. RECORDING is anything `dsc describe
--input` reads (dsc.open): a KITTI-layout folder (velodyne/*.bin and, optionally, poses.txt,
times.txt, calib.txt, as `dsc simulate` writes), a folder of scans, a ROS bag, an MCAP file.
With --verify a match is reported only when registering the two scans accepts it (Open3D).
"""
import argparse
import sys

import dsc


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording", help="KITTI-layout folder, folder of scans, bag, ...")
    ap.add_argument("--threshold", type=float, default=0.71, help="report matches this close (DSC distance)")
    ap.add_argument("--exclude-seconds", type=float, default=30.0, help="only frames this much older are candidates")
    ap.add_argument("--allow-sparse", action="store_true", help="KITTI: accept a folder holding only some scans")
    ap.add_argument("--verify", action="store_true", help="verify every candidate by registration")
    args = ap.parse_args()

    seq = dsc.open(args.recording, allow_sparse=args.allow_sparse)
    times, poses = seq.times, seq.camera_poses
    closure = dsc.LoopClosure(dsc.DSC(), exclude_seconds=args.exclude_seconds, threshold=args.threshold,
                              verify=args.verify)
    print("query_frame,match_frame,distance")
    for i in range(len(seq)):
        t = times[i] if len(times) == len(seq) else 0.1 * i
        pose = poses[i] if len(poses) == len(seq) else None
        m = closure.process(seq[i], frame=i, time=t, camera_pose=pose)
        if m and m["reported"]:
            print(f"{m['query']},{m['match']},{m['distance']:.6g}")
    s = closure.summary()
    msg = f"{len(seq)} frames, {s['reported']} loop closures reported"
    if s["frames"]:
        msg += f"; precision {s['precision']:.3f}, recall {s['recall']:.3f}"
    print(msg, file=sys.stderr)


if __name__ == "__main__":
    try:
        main()
    except dsc.Error as e:
        print(f"loop_closure.py: {e}", file=sys.stderr)
        sys.exit(2)
