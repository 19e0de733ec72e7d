#!/usr/bin/env python3
"""The gltfpack route as a peer row: size and error of our .glb after gltfpack.

usage: gltfpack_peer.py MESHWAVE INPUT.pc2 [--json OUT.json] [--keep DIR]

What a meshoptimizer user would do: `meshwave convert INPUT.pc2 -o x.glb`
(one morph target per frame, doc/formats.md), then `gltfpack -cc` on it. The
row gives the packed file's bytes and bpfv (every byte, like meshwave's) and
its error, measured by `meshwave compare` against INPUT: the frames are read
back from gltfpack's output without -cc (the same quantization; -cc adds
meshopt's compression, lossless on quantized positions: this script does not
decode it to check), as a viewer plays them at the
input's frame times, with gltfpack's vertices matched back to the input's
(gltfpack reorders and merges them).
With --keep, DIR keeps packed.glb and played.pc2 (the frames as played):
meshwave-bench's gltfpack row (codec_gltfpack.c) reads them.
"""
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

COMP = {5120: ("b", 127.0), 5121: ("B", 255.0), 5122: ("h", 32767.0), 5123: ("H", 65535.0),
        5125: ("I", None), 5126: ("f", None)}
SIZE = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
# More gltfpack options, e.g. GLTFPACK_ARGS="-af 25" (default: none, its defaults).
EXTRA = os.environ.get("GLTFPACK_ARGS", "").split()


def load_glb(path):
    b = open(path, "rb").read()
    jlen, = struct.unpack_from("<I", b, 12)
    g = json.loads(b[20:20 + jlen])
    g["_bin"] = b[28 + jlen:]
    return g


def accessor(g, i):
    a = g["accessors"][i]
    v = g["bufferViews"][a["bufferView"]]
    fmt, norm = COMP[a["componentType"]]
    n = SIZE[a["type"]]
    size = struct.calcsize(fmt)
    stride = v.get("byteStride", size * n)
    base = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    out = []
    for k in range(a["count"]):
        t = struct.unpack_from(f"<{n}{fmt}", g["_bin"], base + k * stride)
        if a.get("normalized") and norm:
            t = tuple(max(x / norm, -1.0) for x in t)
        out.append(t)
    return out


def node_matrix(n):
    if "matrix" in n:
        m = n["matrix"]
        return [[m[j * 4 + i] for j in range(4)] for i in range(4)]
    t = n.get("translation", [0, 0, 0])
    x, y, z, w = n.get("rotation", [0, 0, 0, 1])
    s = n.get("scale", [1, 1, 1])
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return [[r[i][j] * s[j] for j in range(3)] + [t[i]] for i in range(3)] + [[0, 0, 0, 1]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def mesh_node(g):
    """The node holding the mesh and its world matrix."""
    def walk(i, parent):
        m = matmul(parent, node_matrix(g["nodes"][i]))
        if "mesh" in g["nodes"][i]:
            return i, m
        for c in g["nodes"][i].get("children", []):
            r = walk(c, m)
            if r:
                return r
        return None
    ident = [[float(i == j) for j in range(4)] for i in range(4)]
    for r in g["scenes"][g.get("scene", 0)]["nodes"]:
        found = walk(r, ident)
        if found:
            return found
    sys.exit("gltfpack's output holds no mesh")


def frames_played(g, times):
    node, world = mesh_node(g)
    prim = g["meshes"][g["nodes"][node]["mesh"]]["primitives"][0]
    base = accessor(g, prim["attributes"]["POSITION"])
    targets = [accessor(g, t["POSITION"]) for t in prim.get("targets", [])]
    anim = g["animations"][0]
    ch = [c for c in anim["channels"] if c["target"]["path"] == "weights"][0]
    s = anim["samplers"][ch["sampler"]]
    keys = [t[0] for t in accessor(g, s["input"])]
    vals = [t[0] for t in accessor(g, s["output"])]
    nt = len(targets)
    out = []
    for t in times:
        k = max([0] + [i for i in range(len(keys)) if keys[i] <= t])
        k1 = min(k + 1, len(keys) - 1)
        f = 0.0 if k1 == k else (t - keys[k]) / (keys[k1] - keys[k])
        w = [vals[k * nt + j] * (1 - f) + vals[k1 * nt + j] * f for j in range(nt)]
        live = [(j, x) for j, x in enumerate(w) if x]
        frame = []
        for v, p in enumerate(base):
            q = [p[c] + sum(x * targets[j][v][c] for j, x in live) for c in range(3)]
            frame.append([world[i][0] * q[0] + world[i][1] * q[1] + world[i][2] * q[2] +
                          world[i][3] for i in range(3)])
        out.append(frame)
    return out


def read_pc2(path):
    b = open(path, "rb").read()
    nv, = struct.unpack_from("<i", b, 16)
    nf, = struct.unpack_from("<i", b, 28)
    vals = struct.unpack_from(f"<{nv * nf * 3}f", b, 32)
    return nv, nf, vals


def match(src, dst, step):
    """For each point of src, the index of the nearest point of dst (a grid
    of cells of size step, searched outwards)."""
    grid = {}
    for i, p in enumerate(dst):
        grid.setdefault(tuple(int(math.floor(c / step)) for c in p), []).append(i)
    out = []
    for p in src:
        c = tuple(int(math.floor(x / step)) for x in p)
        best, r = None, 1
        while best is None:
            cand = [i for dx in range(-r, r + 1) for dy in range(-r, r + 1)
                    for dz in range(-r, r + 1) for i in grid.get((c[0] + dx, c[1] + dy, c[2] + dz), [])]
            if cand:
                best = min(cand, key=lambda i: math.dist(p, dst[i]))
            r += 1
        out.append(best)
    return out


def main():
    mw, src = sys.argv[1], sys.argv[2]
    opts = dict(zip(sys.argv[3::2], sys.argv[4::2]))
    out_json, keep = opts.get("--json"), opts.get("--keep")
    with tempfile.TemporaryDirectory() as tmp:
        d = keep or tmp
        glb, packed, quant = f"{d}/in.glb", f"{d}/packed.glb", f"{d}/quant.glb"
        subprocess.run([mw, "convert", src, "-o", glb], check=True)
        subprocess.run(["gltfpack", "-i", glb, "-o", packed, "-cc", *EXTRA], check=True,
                       capture_output=True)
        subprocess.run(["gltfpack", "-i", glb, "-o", quant, *EXTRA], check=True,
                       capture_output=True)
        nv, nf, vals = read_pc2(src)
        # The frame times our .glb gave (25 fps for a PC2, which has no rate).
        ours = load_glb(glb)
        s = ours["animations"][0]["samplers"][0]
        times = [t[0] for t in accessor(ours, s["input"])]
        played = frames_played(load_glb(quant), times)
        first = [vals[3 * v:3 * v + 3] for v in range(nv)]
        lo = [min(p[c] for p in first) for c in range(3)]
        hi = [max(p[c] for p in first) for c in range(3)]
        idx = match(first, played[0], math.dist(lo, hi) / 200)
        with open(f"{d}/played.pc2", "wb") as f:
            f.write(b"POINTCACHE2\0" + struct.pack("<iiffi", 1, nv, 0.0, 1.0, nf))
            for fr in played:
                f.write(struct.pack(f"<{3 * nv}f", *[c for i in idx for c in fr[i]]))
        cmp = json.loads(subprocess.run([mw, "compare", src, f"{d}/played.pc2", "--json"],
                                        check=True, capture_output=True, text=True).stdout)
        size = os.path.getsize(packed)
    row = {"codec": "gltfpack -cc (of meshwave's .glb)", "input": os.path.basename(src),
           "bytes": size, "bpfv": size * 8.0 / (nv * nf), "rmse_diag": cmp["rmse_diag"],
           "max_diag": cmp["max_diag"], "kg": cmp["kg"]}
    print(f"| {row['codec']} | {row['input']} | {size} | {row['bpfv']:.3f} | "
          f"{row['rmse_diag']:.3e} | {row['max_diag']:.3e} |")
    if out_json:
        with open(out_json, "w") as f:
            json.dump(row, f, indent=1)


main()
