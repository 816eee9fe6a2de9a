#!/usr/bin/python3
"""A decompression bomb for the MCAP reader (standard library only):

  mcap_bomb.py OUT.mcap [BYTES]

writes an MCAP file of one zstd chunk that truly holds BYTES zero bytes (default 1.5 GiB, in 49 KB
of RLE blocks) and declares them in its header. The chunk record lies at offset 37."""
import struct
import sys


def zstd_zeros(n):
    """A zstd frame of n zero bytes in RLE blocks (4 bytes per 128 KiB). Its header states the
    content size and a 128 KiB window, so any decoder streams it."""
    frame = [struct.pack("<IBBQ", 0xFD2FB528, 0xC0, 0x38, n)]
    left = n
    while True:
        step = min(left, 131072)
        left -= step
        frame.append(struct.pack("<I", (left == 0) | (1 << 1) | (step << 3))[:3] + b"\0")
        if left == 0:
            return b"".join(frame)


def write_zstd_bomb_mcap(path, n=3 << 29):
    def record(op, content):
        return struct.pack("<BQ", op, len(content)) + content

    def string(b):
        return struct.pack("<I", len(b)) + b

    frame = zstd_zeros(n)
    magic = b"\x89MCAP0\r\n"
    chunk = struct.pack("<QQQI", 0, 0, n, 0) + string(b"zstd") + struct.pack("<Q", len(frame)) + frame
    with open(path, "wb") as f:
        f.write(magic + record(0x01, string(b"ros2") + string(b"dsc-test")) + record(0x06, chunk) +
                record(0x0F, struct.pack("<I", 0)) + record(0x02, struct.pack("<QQI", 0, 0, 0)) + magic)


if __name__ == "__main__":
    write_zstd_bomb_mcap(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3 << 29)
