#!/usr/bin/env python3
"""Render chosen frames of a point cache to PNG through meshrender, with a fixed camera.

    renderframes.py CACHE.pc2 -o DIR [--frames LIST] [--camera-from REF.pc2]
                    [--topology MESH.obj] [--prefix NAME] [--width W] [--height H]
                    [--azimuth A] [--elevation E] [--distance D] [--plugin-path DIR]

Writes DIR/NAME-FFFF.png for every frame FFFF in LIST, rendered by
    filesrc ! meshcacheparse ! meshrender grid=cylinder ! videoconvert ! pngenc ! multifilesink
LIST is comma-separated frame numbers or start:stop[:step] ranges, as in Python
(negative numbers count from the end: -1 is the last frame); default -1.

meshrender fits its view to the first frame it sees and keeps it. To render
two caches with exactly the same camera (the original and a decoded copy
whose first frame differs by the coding error), the frames are copied into a
temporary PC2 behind the first frame of --camera-from (default: CACHE itself),
and that first picture is discarded. Only the chosen frames are rendered.
The topology defaults to CACHE's NAME.obj beside it.

Also a module: render_frames() and parse_frames() are what paper_figures.py,
preview.sh and the render tests use.
"""
import argparse
import glob
import os
import shutil
import struct
import subprocess
import sys
import tempfile

PC2_MAGIC = b"POINTCACHE2\0"
PC2_HEADER = 32


class Cache:
    """A PC2 file held in memory: its header fields and one bytes object per frame."""

    def __init__(self, path):
        with open(path, "rb") as f:
            data = f.read()
        if len(data) < PC2_HEADER or not data.startswith(PC2_MAGIC):
            raise ValueError("%s: not a PC2 point cache" % path)
        _, self.vertices, self.start, self.rate, self.frames = struct.unpack(
            "<iiffi", data[12:PC2_HEADER])
        size = self.vertices * 12
        if self.vertices <= 0 or self.frames <= 0 or len(data) < PC2_HEADER + size * self.frames:
            raise ValueError("%s: truncated or empty PC2" % path)
        self.path = path
        self._data = data
        self._size = size

    def frame(self, k):
        off = PC2_HEADER + k * self._size
        return self._data[off:off + self._size]


def write_pc2(path, vertices, frames, start=0.0, rate=1.0):
    with open(path, "wb") as f:
        f.write(PC2_MAGIC + struct.pack("<iiffi", 1, vertices, start, rate, len(frames)))
        for fr in frames:
            f.write(fr)


def parse_frames(spec, count):
    """Frame numbers from "0,50,-1" or "0:400:4" (Python index and slice rules)."""
    out = []
    for part in spec.split(","):
        part = part.strip()
        if not part:
            continue
        if ":" in part:
            bits = [int(b) if b.strip() else None for b in part.split(":")]
            if len(bits) > 3 or (len(bits) == 3 and bits[2] == 0):
                raise ValueError("bad frame range %r" % part)
            out.extend(range(count)[slice(*bits)])
        else:
            k = int(part)
            if not -count <= k < count:
                raise ValueError("frame %d out of range (the cache has %d)" % (k, count))
            out.append(k % count)
    if not out:
        raise ValueError("no frames in %r" % spec)
    return out


def render_frames(cache, outdir, frames="-1", camera_from=None, topology=None, prefix="frame",
                  width=640, height=480, azimuth=30.0, elevation=20.0, distance=1.0,
                  plugin_path=None, extra=()):
    """Renders frames of cache to outdir/prefix-FFFF.png and returns their paths in order.

    frames is a spec for parse_frames() or a list of numbers. Raises
    RuntimeError when the pipeline fails, ValueError on bad input."""
    src = Cache(cache)
    ref = Cache(camera_from) if camera_from else src
    if ref.vertices != src.vertices:
        raise ValueError("%s and %s have different vertex counts" % (camera_from, cache))
    if topology is None:
        topology = os.path.splitext(cache)[0] + ".obj"
    if not os.path.exists(topology):
        raise ValueError("no topology: %s" % topology)
    picked = parse_frames(frames, src.frames) if isinstance(frames, str) else list(frames)
    os.makedirs(outdir, exist_ok=True)
    env = dict(os.environ)
    if plugin_path:
        env["GST_PLUGIN_PATH"] = plugin_path
    tmp = tempfile.mkdtemp(prefix="renderframes-", dir=outdir)
    try:
        tmp_pc2 = os.path.join(tmp, "frames.pc2")
        write_pc2(tmp_pc2, src.vertices, [ref.frame(0)] + [src.frame(k) for k in picked])
        pipeline = [
            "gst-launch-1.0", "-q", "filesrc", "location=" + tmp_pc2, "!",
            "meshcacheparse", "topology-location=" + topology, "!",
            "meshrender", "width=%d" % width, "height=%d" % height, "grid=cylinder",
            "camera=first-frame", "azimuth=%g" % azimuth, "elevation=%g" % elevation,
            "distance=%g" % distance] + list(extra) + [
            "!", "videoconvert", "!", "video/x-raw,format=RGB", "!",
            "pngenc", "compression-level=6", "!",
            "multifilesink", "location=" + os.path.join(tmp, "%06d.png")]
        run = subprocess.run(pipeline, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, universal_newlines=True)
        made = sorted(glob.glob(os.path.join(tmp, "*.png")))
        if run.returncode != 0 or len(made) != len(picked) + 1:
            raise RuntimeError("rendering %s: gst-launch-1.0 exit %d, %d of %d pictures\n%s"
                               % (cache, run.returncode, len(made), len(picked) + 1, run.stdout))
        paths = []
        for k, png in zip(picked, made[1:]):
            dst = os.path.join(outdir, "%s-%04d.png" % (prefix, k))
            shutil.move(png, dst)
            paths.append(dst)
        return paths
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv):
    p = argparse.ArgumentParser(description="Render frames of a PC2 with meshrender.")
    p.add_argument("cache")
    p.add_argument("-o", "--output", required=True, help="directory for the PNGs")
    p.add_argument("--frames", default="-1")
    p.add_argument("--camera-from")
    p.add_argument("--topology")
    p.add_argument("--prefix", default="frame")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--azimuth", type=float, default=30.0)
    p.add_argument("--elevation", type=float, default=20.0)
    p.add_argument("--distance", type=float, default=1.0)
    p.add_argument("--plugin-path")
    a = p.parse_args(argv)
    try:
        for path in render_frames(a.cache, a.output, a.frames, a.camera_from, a.topology,
                                  a.prefix, a.width, a.height, a.azimuth, a.elevation,
                                  a.distance, a.plugin_path):
            print(path)
    except (OSError, ValueError, RuntimeError) as e:
        print("renderframes: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
