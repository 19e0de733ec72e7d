#!/usr/bin/env python3
"""Scenes baked through Assimp, checked against the files' own numbers.

usage: scenes.py MESHWAVE TMPDIR

The expected positions are worked out here, independently of meshwave: a
small glTF 2.0 evaluator (accessors, node TRS, LINEAR animation samplers with
slerp, skins, morph targets, as the glTF specification defines them) for
simple_skin.gltf and AnimatedMorphCube.gltf, the keyframes of the MD2 file
decoded from its header, and Assimp's own OBJ export (the `assimp` tool) of
the FBX's rest pose. Exit 77 (skip) without Assimp in meshwave or without
the assimp-testmodels files.
"""
import base64
import json
import math
import os
import random
import struct
import subprocess
import sys

MW, TMP = sys.argv[1], sys.argv[2]
MODELS = os.environ.get("ASSIMP_MODELS", "/usr/share/assimp/models")
SKIN = f"{MODELS}/glTF2/simple_skin/simple_skin.gltf"
CUBE = f"{MODELS}/glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf"
MD2 = f"{MODELS}/MD2/faerie.md2"
FBX = f"{MODELS}/FBX/animation_with_skeleton.fbx"
os.makedirs(TMP, exist_ok=True)
# Under LeakSanitizer, leaks inside Assimp itself are not the tool's.
SUPP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lsan-assimp.supp")
os.environ["LSAN_OPTIONS"] = ":".join(
    x for x in (os.environ.get("LSAN_OPTIONS", ""), f"suppressions={SUPP}") if x)


def skip(why):
    print(f"SKIP: {why}")
    sys.exit(77)


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


def meshwave(*args, want=0):
    r = subprocess.run([MW, *args], capture_output=True, text=True)
    if r.returncode != want:
        fail(f"meshwave {' '.join(args)}: exit {r.returncode}, expected {want}\n{r.stderr}")
    return r


def read_pc2(path):
    with open(path, "rb") as f:
        b = f.read()
    if b[:12] != b"POINTCACHE2\0":
        fail(f"{path}: not a PC2")
    nv, = struct.unpack_from("<i", b, 16)
    nf, = struct.unpack_from("<i", b, 28)
    vals = struct.unpack_from(f"<{nv * nf * 3}f", b, 32)
    return [[vals[(f * nv + v) * 3:(f * nv + v) * 3 + 3] for v in range(nv)] for f in range(nf)]


# ---- a glTF 2.0 evaluator, from the specification ----

COMP = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
SIZE = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load_gltf(path):
    with open(path) as f:
        g = json.load(f)
    bufs = []
    for b in g["buffers"]:
        uri = b["uri"]
        if uri.startswith("data:"):
            bufs.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            with open(os.path.join(os.path.dirname(path), uri), "rb") as f:
                bufs.append(f.read())
    g["_bufs"] = bufs
    return g


def accessor(g, i):
    a = g["accessors"][i]
    v = g["bufferViews"][a["bufferView"]]
    fmt = COMP[a["componentType"]]
    n = SIZE[a["type"]]
    size = struct.calcsize(fmt)
    stride = v.get("byteStride", size * n)
    base = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    buf = g["_bufs"][v["buffer"]]
    out = []
    for k in range(a["count"]):
        t = struct.unpack_from(f"<{n}{fmt}", buf, base + k * stride)
        out.append(t if n > 1 else t[0])
    return out


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def apply(m, p):
    return [m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3] for i in range(3)]


def trs(t, q, s):
    x, y, z, w = q  # glTF stores quaternions as (x, y, z, w)
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return [[r[i][j] * s[j] for j in range(3)] + [t[i]] for i in range(3)] + [[0, 0, 0, 1]]


def node_matrix(n):
    if "matrix" in n:
        m = n["matrix"]  # column-major
        return [[m[j * 4 + i] for j in range(4)] for i in range(4)]
    return trs(n.get("translation", [0, 0, 0]), n.get("rotation", [0, 0, 0, 1]),
               n.get("scale", [1, 1, 1]))


def slerp(a, b, f):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = [-x for x in b], -d
    if d > 0.9995:
        r = [x + f * (y - x) for x, y in zip(a, b)]
    else:
        th = math.acos(min(d, 1.0))
        wa, wb = math.sin((1 - f) * th) / math.sin(th), math.sin(f * th) / math.sin(th)
        r = [wa * x + wb * y for x, y in zip(a, b)]
    n = math.sqrt(sum(x * x for x in r))
    return [x / n for x in r]


def sample(g, sampler, t, width):
    times = accessor(g, sampler["input"])
    vals = accessor(g, sampler["output"])
    rows = [vals[i * width:(i + 1) * width] if width > 1 and not isinstance(vals[0], tuple)
            else vals[i] for i in range(len(times))]
    if t <= times[0]:
        return list(rows[0]), None
    if t >= times[-1]:
        return list(rows[-1]), None
    k = max(i for i in range(len(times)) if times[i] <= t)
    f = (t - times[k]) / (times[k + 1] - times[k])
    return list(rows[k]), (list(rows[k + 1]), f)


def evaluate(g, t):
    """World positions of every mesh instance at time t, in tree order."""
    nodes = [dict(n) for n in g["nodes"]]
    weights = {i: list(g["meshes"][n["mesh"]].get("weights", []))
               for i, n in enumerate(nodes) if "mesh" in n}
    anim = g["animations"][0]
    for ch in anim["channels"]:
        tgt = ch["target"]
        s = anim["samplers"][ch["sampler"]]
        n = tgt["node"]
        width = len(weights.get(n, [])) if tgt["path"] == "weights" else 1
        a, nxt = sample(g, s, t, width)
        if nxt:
            b, f = nxt
            a = slerp(a, b, f) if tgt["path"] == "rotation" else \
                [x + f * (y - x) for x, y in zip(a, b)]
        if tgt["path"] == "weights":
            weights[n] = a
        else:
            nodes[n][tgt["path"]] = a
    world = {}

    def walk(i, parent):
        world[i] = matmul(parent, node_matrix(nodes[i]))
        for c in nodes[i].get("children", []):
            walk(c, world[i])
    ident = [[1 if i == j else 0 for j in range(4)] for i in range(4)]
    for r in g["scenes"][g.get("scene", 0)]["nodes"]:
        walk(r, ident)
    out = []
    for i in sorted(world):
        n = nodes[i]
        if "mesh" not in n:
            continue
        for prim in g["meshes"][n["mesh"]]["primitives"]:
            pos = [list(p) for p in accessor(g, prim["attributes"]["POSITION"])]
            for w, tg in zip(weights[i], prim.get("targets", [])):
                for p, d in zip(pos, accessor(g, tg["POSITION"])):
                    for c in range(3):
                        p[c] += w * d[c]
            if "skin" in n:
                skin = g["skins"][n["skin"]]
                ibm = accessor(g, skin["inverseBindMatrices"])
                jm = [matmul(world[j], [[m[c * 4 + r] for c in range(4)] for r in range(4)])
                      for j, m in zip(skin["joints"], ibm)]
                js = accessor(g, prim["attributes"]["JOINTS_0"])
                ws = accessor(g, prim["attributes"]["WEIGHTS_0"])
                for p, jj, ww in zip(pos, js, ws):
                    acc = [0.0, 0.0, 0.0]
                    for j, w in zip(jj, ww):
                        if w:
                            q = apply(jm[j], p)
                            for c in range(3):
                                acc[c] += w * q[c]
                    out.append(acc)
            else:
                out.extend(apply(world[i], p) for p in pos)
    return out


def check_gltf(path, fps, label, tol):
    g = load_gltf(path)
    pc2 = f"{TMP}/{label}.pc2"
    meshwave("convert", path, "-o", pc2, "--fps", str(fps))
    frames = read_pc2(pc2)
    end = max(max(accessor(g, s["input"])) for s in g["animations"][0]["samplers"])
    if len(frames) != int(end * fps + 1e-3) + 1:
        fail(f"{label}: {len(frames)} frames for {end} s at {fps} fps")
    worst = moved = 0.0
    first = evaluate(g, 0.0)
    for f, got in enumerate(frames):
        want = evaluate(g, f / fps)
        if len(want) != len(got):
            fail(f"{label}: {len(got)} vertices baked, {len(want)} in the file")
        for v, (a, b) in enumerate(zip(got, want)):
            d = max(abs(x - y) for x, y in zip(a, b))
            if d > worst:
                worst = d
            if d > tol:
                fail(f"{label}: frame {f} vertex {v}: baked {a}, expected {b}")
            moved = max(moved, max(abs(x - y) for x, y in zip(b, first[v])))
    if moved < 100 * tol:
        fail(f"{label}: the reference does not move ({moved}): the test checks nothing")
    print(f"{label}: {len(frames)} frames match the file's own numbers "
          f"(max error {worst:.2e}, motion {moved:.3g})")


# ---- MD2: keyframes decoded from the file ----

def md2_keyframes(path):
    with open(path, "rb") as f:
        b = f.read()
    h = struct.unpack_from("<4s16i", b, 0)
    num_xyz, num_frames, ofs_frames, framesize = h[6], h[10], h[14], h[4]
    frames = []
    for k in range(num_frames):
        o = ofs_frames + k * framesize
        scale = struct.unpack_from("<3f", b, o)
        trans = struct.unpack_from("<3f", b, o + 12)
        vs = []
        for v in range(num_xyz):
            x, y, z, _ = struct.unpack_from("<4B", b, o + 40 + 4 * v)
            vs.append(tuple(c * s + t for c, s, t in zip((x, y, z), scale, trans)))
        frames.append(vs)
    return frames


def point_set(points, step):
    return {tuple(round(c / step) for c in p) for p in points}


def misses(points, grid, step):
    """How many points have no point of grid within about step (the grid's
    cells and their neighbours, so a value on a cell border finds its twin)."""
    bad = 0
    for p in points:
        c = tuple(round(x / step) for x in p)
        if not any((c[0] + i, c[1] + j, c[2] + k) in grid
                   for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)):
            bad += 1
    return bad


def check_md2():
    keys = md2_keyframes(MD2)
    pc2 = f"{TMP}/faerie.pc2"
    meshwave("convert", MD2, "-o", pc2)
    frames = read_pc2(pc2)
    if len(frames) != len(keys):
        fail(f"md2: {len(frames)} frames, the file has {len(keys)} keyframes")
    # Assimp's MD2 loader turns Quake's z-up axes into y-up: (x, y, z) -> (x, z, -y).
    step = 1e-3
    distinct = 0
    for k, (got, want) in enumerate(zip(frames, keys)):
        want = [(x, z, -y) for x, y, z in want]
        a, b = point_set(got, step), point_set(want, step)
        bad = misses(got, b, step) + misses(want, a, step)
        if bad:
            fail(f"md2: frame {k}: {bad} positions differ from keyframe {k}")
        distinct += k > 0 and b != point_set([(x, z, -y) for x, y, z in keys[k - 1]], step)
    if distinct < len(keys) // 2:
        fail("md2: the keyframes barely change: the test checks nothing")
    print(f"md2: {len(frames)} frames match the file's keyframes")


# ---- FBX: the rest pose at its bind time, and motion ----

def check_fbx():
    obj = f"{TMP}/fbx-rest.obj"
    r = subprocess.run(["assimp", "export", FBX, obj], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"assimp export: {r.stderr}")
    with open(obj) as f:
        rest = [tuple(map(float, l.split()[1:4])) for l in f if l.startswith("v ")]
    pc2 = f"{TMP}/fbx.pc2"
    meshwave("convert", FBX, "-o", pc2)
    frames = read_pc2(pc2)
    lo = [min(p[c] for p in rest) for c in range(3)]
    hi = [max(p[c] for p in rest) for c in range(3)]
    diag = math.dist(lo, hi)
    # Within about 1e-4 of the diagonal.
    step = 1e-4 * diag
    bad0 = misses(frames[0], point_set(rest, step), step)
    if bad0:
        fail(f"fbx: frame 0 (the bind time): {bad0} of {len(frames[0])} vertices are not "
             f"at the rest pose Assimp exports")
    moved = max(math.dist(a, b) for f in frames for a, b in zip(f, frames[0]))
    if moved < 0.01 * diag:
        fail(f"fbx: the mesh does not move ({moved} against a diagonal of {diag})")
    print(f"fbx: frame 0 is the rest pose; vertices move up to {moved / diag:.3f} diagonals")


def check_bad():
    bad = f"{TMP}/garbage.fbx"
    with open(bad, "wb") as f:
        f.write(bytes((i * 97 + 13) % 256 for i in range(4096)))
    cut = f"{TMP}/cut.fbx"
    with open(FBX, "rb") as f, open(cut, "wb") as o:
        o.write(f.read()[:20000])
    for path in (bad, cut):
        r = meshwave("encode", path, "-o", f"{TMP}/bad.mwv", want=1)
        if os.path.basename(path) not in r.stderr or "\n" in r.stderr.strip():
            fail(f"{path}: expected one line naming the file, got: {r.stderr!r}")
        if os.path.exists(f"{TMP}/bad.mwv"):
            fail(f"{path}: an output was left behind")
    r = meshwave("encode", f"{MODELS}/MS3D/Wuson.ms3d", "-o", f"{TMP}/bad.mwv", want=1)
    if "no animation" not in r.stderr:
        fail(f"a static file: {r.stderr!r}")
    r = meshwave("encode", SKIN, "-o", f"{TMP}/bad.mwv", "--animation", "nope", want=1)
    if "no animation 'nope'" not in r.stderr:
        fail(f"an unknown clip: {r.stderr!r}")
    print("bad input: one clear line, exit 1, no output")


def morph_gltf(path, target_vertices):
    """A triangle with one morph target of target_vertices vertices (the
    mesh has 3), its weight animated from 0 to 1 over a second."""
    pos = [0, 0, 0, 1, 0, 0, 0, 1, 0]
    tgt = [0, 0, 1] * target_vertices
    blob = (struct.pack(f"<{len(pos)}f", *pos) + struct.pack(f"<{len(tgt)}f", *tgt) +
            struct.pack("<4f", 0.0, 1.0, 0.0, 1.0) + struct.pack("<3H2x", 0, 1, 2))
    t = 36 + 12 * target_vertices
    views = [(0, 36), (36, 12 * target_vertices), (t, 8), (t + 8, 8), (t + 16, 6)]
    g = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," +
                     base64.b64encode(blob).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": target_vertices, "type": "VEC3",
             "min": [0, 0, 1], "max": [0, 0, 1]},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR",
             "min": [0], "max": [1]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5123, "count": 3, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 4,
                                    "targets": [{"POSITION": 1}]}], "weights": [0]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}], "scene": 0,
        "animations": [{"samplers": [{"input": 2, "output": 3, "interpolation": "LINEAR"}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}],
    }
    with open(path, "w") as f:
        json.dump(g, f)


def check_topology_change():
    """A morph target of 4 vertices on a mesh of 3: Assimp only warns and
    keeps the mesh's positions for it, so the clip would bake still. It is
    refused; the same file with a target of 3 vertices bakes and moves."""
    bad, good = f"{TMP}/target4.gltf", f"{TMP}/target3.gltf"
    morph_gltf(bad, 4)
    morph_gltf(good, 3)
    out = f"{TMP}/target.pc2"
    if os.path.exists(out):
        os.remove(out)
    r = meshwave("convert", bad, "-o", out, want=1)
    if "changes the topology" not in r.stderr or "target4.gltf" not in r.stderr:
        fail(f"a target of another vertex count: {r.stderr!r}")
    if os.path.exists(out):
        fail("a target of another vertex count: an output was left behind")
    meshwave("convert", good, "-o", out)
    last = read_pc2(out)[-1]
    if len(last) != 3 or any(abs(p[2] - 1.0) > 1e-6 for p in last):
        fail(f"a target of 3 vertices: the last frame is {last}, not moved to z = 1")
    print("topology change: a morph target of another vertex count is refused")


def refused_or_read(args):
    """Runs meshwave: exit 0, or 1 with its message; never a signal or a hang."""
    r = subprocess.run([MW, *args], capture_output=True, text=True, timeout=120)
    return r.returncode == 0 or (r.returncode == 1 and r.stderr.startswith("meshwave: ")), r


def check_broken_assets():
    """Assimp's own broken test files: each refused with a message or read."""
    d = f"{MODELS}/glTF2"
    names = ["IndexOutOfRange/IndexOutOfRange.gltf", "IndexOutOfRange/AllIndicesOutOfRange.gltf",
             "RecursiveNodes/RecursiveNodes.gltf", "IncorrectVertexArrays/Cube.gltf",
             "MissingBin/BoxTextured.gltf", "TestNoRootNode/NoScene.gltf",
             "TestNoRootNode/SceneWithoutNodes.gltf"] + \
            [f"wrongTypes/bad{k}.gltf" for k in ("Array", "Extension", "Number", "Object",
                                                 "String", "Uint")]
    n = 0
    for name in names:
        if not os.path.exists(f"{d}/{name}"):
            continue
        for cmd in (["info", f"{d}/{name}"], ["convert", f"{d}/{name}", "-o", f"{TMP}/b.pc2"]):
            ok, r = refused_or_read(cmd)
            if not ok:
                fail(f"meshwave {' '.join(cmd)}: exit {r.returncode}: {r.stderr[:300]}")
        n += 1
    print(f"broken assets: {n} of Assimp's broken glTF files refused or read cleanly")


def write_two_meshes(path):
    """A glTF of two meshes on two nodes, the second one moving: the merge
    and --mesh are checked against the evaluator above."""
    tri = [0, 0, 0, 1, 0, 0, 0, 1, 0]
    quad = [0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]
    times = [0.0, 1.0]
    moves = [0, 0, 0, 0.5, 2.0, -1.0]
    idx = [0, 1, 2, 0, 2, 3]
    blob = struct.pack(f"<{len(tri)}f", *tri) + struct.pack(f"<{len(quad)}f", *quad) + \
        struct.pack("<2f", *times) + struct.pack("<6f", *moves) + struct.pack("<6H", *idx)
    views, off = [], 0
    for n in (36, 48, 8, 24, 12):
        views.append({"buffer": 0, "byteOffset": off, "byteLength": n})
        off += n
    g = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"children": [1, 2]}, {"mesh": 0, "translation": [3, 0, 0]},
                  {"mesh": 1, "rotation": [0, 0.6, 0, 0.8]}],
        "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0},
                                                   "indices": 5}]},
                   {"name": "quad", "primitives": [{"attributes": {"POSITION": 1},
                                                    "indices": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 1], "max": [1, 1, 1]},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR",
             "min": [0], "max": [1]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"},
            {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5123, "count": 3, "type": "SCALAR"}],
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(blob).decode()}],
        "animations": [{"name": "slide", "channels": [{"sampler": 0, "target": {
            "node": 2, "path": "translation"}}], "samplers": [{"input": 2, "output": 3}]}],
    }
    with open(path, "w") as f:
        json.dump(g, f)
    return load_gltf(path)


def check_info(path, label):
    """info --json against the glTF's own numbers: clip name and duration,
    the rate from the smallest step between keys (kept within 10..120 fps),
    the frame count, the mesh's vertices, triangles and targets."""
    g = load_gltf(path)
    j = json.loads(meshwave("info", path, "--json").stdout)
    anim = g["animations"][0]
    times = sorted({t for s in anim["samplers"] for t in accessor(g, s["input"])})
    gap = min(b - a for a, b in zip(times, times[1:]))
    fps = min(max(round(1 / gap, 3), 10), 120)
    clip = j["clips"][0]
    if clip["name"] != anim.get("name", "") or abs(clip["duration"] - times[-1]) > 1e-4 or \
            abs(clip["fps"] - fps) > 1e-3 or clip["frames"] != int(times[-1] * fps + 1e-3) + 1:
        fail(f"{label}: info says {clip}; the file: {anim.get('name')}, {times[-1]} s, "
             f"keys every {gap} s")
    prim = g["meshes"][0]["primitives"][0]
    mesh = j["meshes"][0]
    want = (g["accessors"][prim["attributes"]["POSITION"]]["count"],
            g["accessors"][prim["indices"]]["count"] // 3, len(prim.get("targets", [])))
    if (mesh["vertices"], mesh["triangles"], mesh["morph_targets"]) != want:
        fail(f"{label}: info says {mesh}; the file: {want}")
    print(f"{label}: info lists the clip and the mesh as the file has them")


def check_md2_resampled():
    """--fps 20 on a 10 fps MD2: even frames are the keyframes (checked
    against the file above), odd ones halfway between."""
    keys = read_pc2(f"{TMP}/faerie.pc2")
    meshwave("convert", MD2, "-o", f"{TMP}/faerie20.pc2", "--fps", "20")
    frames = read_pc2(f"{TMP}/faerie20.pc2")
    if len(frames) != 2 * len(keys) - 1:
        fail(f"md2 at 20 fps: {len(frames)} frames for {len(keys)} keyframes")
    for f, got in enumerate(frames):
        a, b = keys[f // 2], keys[min(f // 2 + 1, len(keys) - 1)]
        for v in range(len(got)):
            want = a[v] if f % 2 == 0 else [(x + y) / 2 for x, y in zip(a[v], b[v])]
            if max(abs(x - y) for x, y in zip(got[v], want)) > 1e-4:
                fail(f"md2 at 20 fps: frame {f} vertex {v}: {got[v]}, expected {want}")
    print("md2 at 20 fps: keyframes and their midpoints")


def check_merge_and_pick():
    path = f"{TMP}/two.gltf"
    g = write_two_meshes(path)
    fps = 8
    for args, pick, label in (([], slice(0, 7), "merged"), (["--mesh", "quad"], slice(3, 7),
                              "--mesh quad"), (["--mesh", "0"], slice(0, 3), "--mesh 0"),
                              (["--animation", "slide"], slice(0, 7), "--animation slide"),
                              (["--animation", "0"], slice(0, 7), "--animation 0")):
        meshwave("convert", path, "-o", f"{TMP}/two.pc2", "--fps", str(fps), *args)
        frames = read_pc2(f"{TMP}/two.pc2")
        if len(frames) != fps + 1:
            fail(f"two meshes, {label}: {len(frames)} frames, expected {fps + 1}")
        for f, got in enumerate(frames):
            want = evaluate(g, f / fps)[pick]
            if len(got) != len(want) or any(max(abs(x - y) for x, y in zip(a, b)) > 1e-5
                                            for a, b in zip(got, want)):
                fail(f"two meshes, {label}: frame {f}: baked {got}, expected {want}")
    r = meshwave("convert", path, "-o", f"{TMP}/two.pc2", "--mesh", "nope", want=1)
    if "no mesh 'nope'" not in r.stderr:
        fail(f"--mesh nope: {r.stderr!r}")
    print("two meshes: merged, --mesh by name and index, --animation by name and index")


def check_hostile():
    """Cut and damaged copies of each asset: exit 0 or 1 with a message, never
    a crash (a signal) or a hang (the timeout)."""
    rnd = random.Random(19)
    n = 0
    for path in (SKIN, CUBE, MD2, FBX, f"{MODELS}/X/anim_test.x"):
        with open(path, "rb") as f:
            data = f.read()
        ext = os.path.splitext(path)[1]
        for i in range(16):
            b = bytearray(data)
            if i < 6:
                b = b[:len(b) * i // 6 + rnd.randrange(16)]
            else:
                for _ in range(i):
                    b[rnd.randrange(len(b))] = rnd.randrange(256)
            q = f"{TMP}/hostile{ext}"
            with open(q, "wb") as f:
                f.write(b)
            ok, r = refused_or_read(["convert", q, "-o", f"{TMP}/hostile.pc2"])
            if not ok:
                keep = f"{TMP}/crash-{n}{ext}"
                os.replace(q, keep)
                fail(f"{path}, copy {i} (kept as {keep}): exit {r.returncode}: {r.stderr[:300]}")
            n += 1
    print(f"hostile input: {n} cut or damaged files, each refused or read, none crashed")


def main():
    if not all(os.path.exists(p) for p in (SKIN, CUBE, MD2, FBX)):
        skip(f"assimp-testmodels is not installed under {MODELS}")
    r = subprocess.run([MW, "info", SKIN], capture_output=True, text=True)
    if "without Assimp" in r.stderr:
        # What a build without Assimp must say, on every command.
        for args in (["encode", FBX, "-o", f"{TMP}/x.mwv"], ["convert", MD2, "-o",
                                                            f"{TMP}/x.pc2"]):
            r = meshwave(*args, want=1)
            if "without Assimp" not in r.stderr:
                fail(f"meshwave {' '.join(args)}: {r.stderr!r}")
        skip("meshwave was built without Assimp (its messages checked)")
    if r.returncode != 0 or "clips: 1" not in r.stdout or "10 vertices" not in r.stdout:
        fail(f"info on simple_skin.gltf: {r.stdout}{r.stderr}")
    check_gltf(SKIN, 10, "simple_skin", 1e-5)
    check_gltf(CUBE, 30, "morph_cube", 1e-5)
    check_md2()
    check_md2_resampled()
    check_info(SKIN, "simple_skin")
    check_info(CUBE, "morph_cube")
    check_merge_and_pick()
    check_bad()
    check_topology_change()
    check_broken_assets()
    check_hostile()
    if subprocess.run(["sh", "-c", "command -v assimp"], capture_output=True).returncode:
        skip("the assimp tool (assimp-utils) is missing for the FBX rest pose")
    check_fbx()


main()
