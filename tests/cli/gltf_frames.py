#!/usr/bin/env python3
"""Checks that a .glb or .gltf written by meshwave plays the frames of a PC2.

usage: gltf_frames.py FILE.glb|FILE.gltf FRAMES.pc2

Reads the glTF as a viewer would (the node's mesh, POSITION plus the morph
targets weighted by the animation at each key time) and compares every frame
with the PC2's, to float32 rounding: a target holds frame - frame 0 as a
float, so base + delta may miss the frame by an ulp of the larger of the two.
"""
import base64
import json
import struct
import sys


def load(path):
    b = open(path, "rb").read()
    if b[:4] == b"glTF":
        jlen, = struct.unpack_from("<I", b, 12)
        g = json.loads(b[20:20 + jlen])
        blen, = struct.unpack_from("<I", b, 20 + jlen)
        return g, b[28 + jlen:28 + jlen + blen]
    g = json.loads(b)
    return g, base64.b64decode(g["buffers"][0]["uri"].split(",", 1)[1])


def floats(g, buf, i):
    a = g["accessors"][i]
    v = g["bufferViews"][a["bufferView"]]
    n = {"SCALAR": 1, "VEC3": 3}[a["type"]]
    return struct.unpack_from(f"<{a['count'] * n}f", buf, v["byteOffset"] + a.get("byteOffset", 0))


def main():
    g, buf = load(sys.argv[1])
    pc2 = open(sys.argv[2], "rb").read()
    nv, = struct.unpack_from("<i", pc2, 16)
    nf, = struct.unpack_from("<i", pc2, 28)
    prim = g["meshes"][0]["primitives"][0]
    base = floats(g, buf, prim["attributes"]["POSITION"])
    targets = [floats(g, buf, t["POSITION"]) for t in prim.get("targets", [])]
    if len(base) != 3 * nv:
        sys.exit(f"{len(base) // 3} vertices, the PC2 has {nv}")
    s = g["animations"][0]["samplers"][0]
    times = floats(g, buf, s["input"])
    weights = floats(g, buf, s["output"])
    if len(times) != nf:
        sys.exit(f"{len(times)} keys, the PC2 has {nf} frames")
    nt = len(targets)
    for f in range(nf):
        w = weights[f * nt:(f + 1) * nt]
        want = struct.unpack_from(f"<{3 * nv}f", pc2, 32 + f * nv * 12)
        for i in range(3 * nv):
            p = base[i] + sum(w[t] * targets[t][i] for t in range(nt) if w[t])
            ulp = 2.0 ** -23 * max(abs(base[i]), abs(want[i]), 1e-30)
            if abs(p - want[i]) > 2 * ulp:
                sys.exit(f"frame {f}, value {i}: the glTF plays {p}, the PC2 has {want[i]}")
    print(f"{sys.argv[1]}: {nf} frames of {nv} vertices play back to float32 rounding")


main()
