#!/usr/bin/env python3
"""Writes the seed corpora of the reader and round-trip fuzz targets into
tests/fuzz/corpus/{pc2,mdd,obj,roundtrip}: small valid files of each kind
and a few near misses, so that a campaign starts inside the formats.
usage: seeds.py [CORPUS_DIR]   (default: corpus/ beside this script)"""
import math, os, struct, sys

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), 'corpus')


def grid(n, frames):
    """An n x n grid waving in z, and its triangles."""
    pos = [[(i / (n - 1), j / (n - 1), 0.1 * math.sin(6.28 * (i / (n - 1) + t / 8)))
            for j in range(n) for i in range(n)] for t in range(frames)]
    tris = [(j * n + i, j * n + i + 1, j * n + i + n) for j in range(n - 1) for i in range(n - 1)]
    tris += [(j * n + i + 1, j * n + i + n + 1, j * n + i + n) for j in range(n - 1) for i in range(n - 1)]
    return pos, tris


def pc2(pos, start=0.0, rate=1.0):
    out = b'POINTCACHE2\0' + struct.pack('<iiffi', 1, len(pos[0]), start, rate, len(pos))
    return out + b''.join(struct.pack('<fff', *v) for f in pos for v in f)


def mdd(pos, fps=25.0):
    out = struct.pack('>ii', len(pos), len(pos[0]))
    out += b''.join(struct.pack('>f', t / fps) for t in range(len(pos)))
    return out + b''.join(struct.pack('>fff', *v) for f in pos for v in f)


def obj(verts, faces):
    return (''.join('v %r %r %r\n' % v for v in verts) +
            ''.join('f ' + ' '.join(faces_i) + '\n' for faces_i in faces)).encode()


def write(kind, name, data):
    os.makedirs(os.path.join(root, kind), exist_ok=True)
    with open(os.path.join(root, kind, name), 'wb') as f:
        f.write(data)


pos, tris = grid(4, 3)
one = [[(0.5, -1.0, 2.0)]]
write('pc2', 'grid4x3.pc2', pc2(pos))
write('pc2', 'one-vertex.pc2', pc2(one, 10.0, 0.5))
write('pc2', 'truncated.pc2', pc2(pos)[:-7])
write('pc2', 'header-only.pc2', pc2(pos)[:32])
write('pc2', 'nan.pc2', pc2([[(float('nan'), 0.0, 0.0)]]))
write('mdd', 'grid4x3.mdd', mdd(pos))
write('mdd', 'one-vertex.mdd', mdd(one))
write('mdd', 'uneven-times.mdd', mdd(pos)[:8] + struct.pack('>fff', 0, 0.1, 0.35) + mdd(pos)[20:])
write('mdd', 'truncated.mdd', mdd(pos)[:-5])
write('obj', 'grid4.obj', obj(pos[0], [[str(a + 1), str(b + 1), str(c + 1)] for a, b, c in tris]))
write('obj', 'quad-slashes.obj', b'# a quad with texture and normal indices\n'
      b'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n'
      b'f 1/1/1 2/1/1 3/1/1 4/1/1\n')
write('obj', 'negative-bom.obj', b'\xef\xbb\xbfv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf -3 -2 -1\r\n')
write('obj', 'no-faces.obj', b'v 1e-3 2.5E+2 -0.0\nv 3 4 5\n')
write('obj', 'bad-index.obj', b'v 0 0 0\nv 1 0 0\nf 1 2 3\n')


def roundtrip(nv, nf, tris, mode, values, scale=128):
    """The round-trip target's input: counts, mode, scale (128: int8 values
    in 1/64 units), triangles, positions."""
    out = bytes([nv - 1, nf - 1, len(tris), mode, scale])
    out += bytes(i for t in tris for i in t)
    if mode & 0x80:
        return out + bytes(max(-128, min(127, round(v * 64))) & 0xff for v in values)
    return out + b''.join(struct.pack('<f', v) for v in values)


flat = [c for f in grid(4, 12)[0] for v in f for c in v]
write('roundtrip', 'grid-int8-effort1', roundtrip(16, 12, tris, 0x92, flat))
write('roundtrip', 'grid-float-segments', roundtrip(16, 12, tris, 0x03, flat))
write('roundtrip', 'grid-float-bpfv', roundtrip(16, 12, tris, 0x16, flat))
write('roundtrip', 'grid-int8-paper', roundtrip(16, 12, tris, 0x81, flat))
write('roundtrip', 'grid-int8-progressive', roundtrip(16, 12, tris, 0x85, flat))
write('roundtrip', 'one-vertex-still', roundtrip(1, 5, [], 0x04, [1.0, 2.0, 3.0] * 5))
write('roundtrip', 'points-large', roundtrip(3, 4, [(0, 1, 2)], 0x08,
                                               [1e6 * (k % 5) for k in range(36)]))
# Vertices that swap sides every frame, 1e37 apart: near the top of the
# float range, where differences overflow.
swap = [c for f in range(4) for v in range(3) for c in ((1 if (v + f) % 2 else -1) * 100 / 64, 0.75, -0.75)]
write('roundtrip', 'swapping-huge', roundtrip(3, 4, [(0, 1, 2)], 0x80, swap, scale=250))
