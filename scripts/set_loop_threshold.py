#!/usr/bin/env python3
"""Write a verification gate into a DSC model file: the config's `loop_threshold` (dsc loop
registers only candidates within it; docs/loop_closure.md), chosen on validation by
scripts/choose_verification_gate.py. The weights are copied byte for byte; the header and the
FNV-1a checksum are rewritten (the container's layout: src/model/model_file.cpp).

  scripts/set_loop_threshold.py IN.dscm OUT.dscm THRESHOLD
"""
import json
import math
import os
import struct
import sys

FNV_BASIS = 1469598103934665603
FNV_PRIME = 1099511628211


def fnv1a(data):
    h = FNV_BASIS
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return h


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, t = sys.argv[1], sys.argv[2], float(sys.argv[3])
    if not (t > 0 and math.isfinite(t)):
        sys.exit(f"set_loop_threshold: {t} is not a positive distance")
    b = open(src, "rb").read()
    if len(b) < 28 or b[:8] != b"DSCMODEL":
        sys.exit(f"{src}: not a DSC model file")
    if fnv1a(b[:-8]) != struct.unpack("<Q", b[-8:])[0]:
        sys.exit(f"{src}: checksum mismatch")
    (j,) = struct.unpack("<Q", b[12:20])
    header = json.loads(b[20:20 + j])
    # The library keeps the gate as a float32: store that value, as DscMethod::save writes it.
    header["config"]["loop_threshold"] = struct.unpack("<f", struct.pack("<f", t))[0]
    text = json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    body = b[:12] + struct.pack("<Q", len(text)) + text + b[20 + j:-8]
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(body + struct.pack("<Q", fnv1a(body)))
    os.replace(tmp, dst)
    print(f"{dst}: loop_threshold {header['config']['loop_threshold']}")


if __name__ == "__main__":
    main()
