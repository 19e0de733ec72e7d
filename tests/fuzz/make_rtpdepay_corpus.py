#!/usr/bin/env python3
"""Writes the seeds of fuzz_rtpdepay (tests/fuzz/corpus/rtpdepay/) from .mwv
files: each packet cut into X-MESHWAVE RTP payloads (doc/rtp.md section 3) as
rtpmeshwavepay cuts them, in the input format fuzz_rtpdepay.c describes.

  tests/fuzz/make_rtpdepay_corpus.py tests/golden/*.mwv
"""
import os
import struct
import sys
import zlib

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "rtpdepay")


def packets(path):
    data = open(path, "rb").read()
    pos = 0
    while pos + 10 <= len(data):
        assert data[pos:pos + 2] == b"MW", path
        (n,) = struct.unpack_from("<I", data, pos + 2)
        yield data[pos + 6:pos + 6 + n]
        pos += n + 10


def payloads(pkts, body):
    """Yields (payload, packet type) per RTP packet, with the ident of the
    header the packet belongs to."""
    ident = 0
    for p in pkts:
        ptype = p[0]  # the first byte is the type (doc/format.md section 2)
        if ptype == 0:
            ident = zlib.crc32(p) & 0xFFFFFF
        for off in range(0, len(p), body):
            first, last = off == 0, off + body >= len(p)
            frag = 0 if first and last else 1 if first else 3 if last else 2
            head = struct.pack(">I", ident)[1:] + bytes([frag << 6 | ptype << 4])
            yield head + struct.pack(">I", off) + p[off:off + body]


def write(name, bound, items):
    out = bytearray([bound])
    for flags, pl in items:
        out += bytes([flags]) + struct.pack(">H", len(pl)) + pl
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(out)


def main():
    os.makedirs(OUT, exist_ok=True)
    for path in sys.argv[1:]:
        base = os.path.splitext(os.path.basename(path))[0]
        pkts = list(packets(path))
        # Whole at a common MTU, fragmented small, and with a piece lost.
        write(base + "-whole", 7, [(0, p) for p in payloads(pkts, 1392)])
        small = [(0, p) for p in payloads(pkts, 100)]
        write(base + "-frag100", 7, small)
        lost = small[:3] + [(1, pl) for _, pl in small[4:5]] + small[5:]
        write(base + "-lost", 7, lost)
        # A bound of 1 KiB, smaller than the packets being rebuilt.
        write(base + "-bound1k", 0, small)


if __name__ == "__main__":
    main()
