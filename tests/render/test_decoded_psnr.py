#!/usr/bin/env python3
"""Rendered quality: the decoded cloth must look like the original.

    test_decoded_psnr.py --meshwave EXE --plugin-path DIR [--workdir DIR]
                         [--width W] [--height H] [--threshold DB]
                         [--images DIR] [--update-doc FILE]

Simulates the cloth drape (400 frames), encodes it with the default profile
at its default quality (--rmse 1e-4), decodes it, renders frames 0, 50, ...,
350 and 399 of the original and of the decoded copy with meshrender (320x240,
grid=cylinder, one camera fitted to the original's first frame) and checks
that the PSNR of every decoded picture against the original's is at least
THRESHOLD_DB.

Negative control, so that the test can fail: the paper profile at keep 1%
(which visibly wrecks the cloth) must be below the threshold on every one of
those frames. The paper profile at keep 10% is measured and printed, not
judged.

--images DIR writes quality-frames.png (original, decoded, and their
difference times 8, over time) and psnr-ladder.png (what a PSNR looks like:
the default profile at coarser --rmse settings), and --update-doc FILE
replaces the table between <!-- rendered-quality: begin --> and
<!-- rendered-quality: end --> in FILE with the measured PSNRs.
Exit status: 0 pass, 1 fail, 77 skip (no gst-launch-1.0).
"""
import argparse
import math
import os
import shutil
import subprocess
import sys

SOURCE = os.environ.get("MESHWAVE_SOURCE") or os.path.dirname(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.join(SOURCE, "examples"))
import paper_figures  # noqa: E402
import pngpsnr  # noqa: E402
import renderframes  # noqa: E402

# The bar, chosen by looking at the pictures side by side, original next to
# decoded, at 1x and 2x (psnr-ladder.png in doc/results.md, "Rendered
# quality"). Small vertex errors show as changed shading in the cloth's folds
# and as a mottle over the flat disc of frame 0. At 39-40 dB we saw them side
# by side: a fold of the hem with another shape (frame 200, --rmse 2e-3), a
# faint mottle over the disc (frame 0, --rmse 3e-4). At 42.6 dB (frame 200,
# --rmse 1e-3) we had to flick between the two to see a highlight move; at
# 45 dB and above the drape showed nothing, and the flat disc at 2x only a
# very faint mottle when we looked for it. 42 dB is the edge of visibility.
THRESHOLD_DB = 42.0

FRAMES = "0:400:50,-1"
CAMERA = paper_figures.CAMERA
LADDER_RMSE = ["1e-4", "3e-4", "1e-3", "2e-3", "4e-3"]
BEGIN = "<!-- rendered-quality: begin -->"
END = "<!-- rendered-quality: end -->"


def montage():
    """ImageMagick's montage, with a font it knows for the labels: DejaVu
    (fonts-dejavu-core) where it has it, else its own default."""
    fonts = subprocess.run(["convert", "-list", "font"], stdout=subprocess.PIPE,
                           stderr=subprocess.DEVNULL, text=True).stdout
    return ["montage", "-font", "DejaVu-Sans"] if "DejaVu-Sans\n" in fonts else ["montage"]


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True)
    if r.returncode != 0:
        raise RuntimeError("%s: exit %d\n%s" % (" ".join(cmd), r.returncode, r.stderr))
    return r.stdout


class Bench:
    def __init__(self, a):
        self.a = a
        self.mw = a.meshwave
        self.work = a.workdir
        self.cloth = os.path.join(self.work, "cloth.pc2")
        self.topo = os.path.join(self.work, "cloth.obj")

    def render(self, pc2, prefix, frames=FRAMES):
        return renderframes.render_frames(
            pc2, os.path.join(self.work, "png"), frames, camera_from=self.cloth,
            topology=self.topo, prefix=prefix, width=self.a.width, height=self.a.height,
            plugin_path=self.a.plugin_path, **CAMERA)

    def coded(self, name, args, frames=FRAMES):
        """Encodes, decodes and renders; returns (bpfv, [png paths])."""
        mwv = os.path.join(self.work, name + ".mwv")
        dec = os.path.join(self.work, name + ".pc2")
        run([self.mw, "encode", self.cloth, "-o", mwv] + args)
        info = paper_figures.run_json([self.mw, "info", mwv, "--json"])
        run([self.mw, "decode", mwv, "-o", dec])
        return info["bpfv"], self.render(dec, name, frames)


def frame_of(path):
    return int(os.path.splitext(path)[0].rsplit("-", 1)[1])


def psnrs(ref_pngs, test_pngs):
    out = []
    for r, t in zip(ref_pngs, test_pngs):
        out.append(pngpsnr.psnr(pngpsnr.read_png(r)[2], pngpsnr.read_png(t)[2]))
    return out


def fmt(db):
    return "inf" if math.isinf(db) else "%.1f" % db


def table(frames, rows, a, vertices):
    head = "| stream | bpfv | " + " | ".join("frame %d" % f for f in frames) + " | min |"
    lines = [head, "|---|---:|" + "---:|" * (len(frames) + 1)]
    for label, bpfv, dbs in rows:
        lines.append("| %s | %.3f | %s | **%s** |" % (
            label, bpfv, " | ".join(fmt(d) for d in dbs), fmt(min(dbs))))
    lines.append("")
    lines.append("PSNR in dB over RGB of each decoded frame's rendering against the "
                 "original's, %dx%d, cloth of %d vertices and 400 frames; the test "
                 "asks for at least %.0f dB from the default profile and less than "
                 "that on every frame from the paper profile at keep 1%%. Made by "
                 "`tests/render/test_decoded_psnr.py`."
                 % (a.width, a.height, vertices, a.threshold))
    return "\n".join(lines) + "\n"


def make_images(b, ref, dec, dec_dbs, outdir):
    """quality-frames.png: original / decoded / diff x8 over time; psnr-ladder.png."""
    if not shutil.which("montage"):
        raise RuntimeError("ImageMagick montage not found: cannot write the images")
    os.makedirs(outdir, exist_ok=True)
    pick = [0, 2, 4, len(ref) - 1]
    diffs = []
    for i in pick:
        wr, hr, pr = pngpsnr.read_png(ref[i])
        _, _, pd = pngpsnr.read_png(dec[i])
        path = os.path.join(b.work, "diff-%04d.png" % frame_of(ref[i]))
        pngpsnr.write_png(path, wr, hr, bytes(min(255, 8 * abs(x - y)) for x, y in zip(pr, pd)))
        diffs.append(path)
    args = montage() + ["-pointsize", str(max(9, b.a.width // 28))]
    for i in pick:
        args += ["-label", "original, frame %d" % frame_of(ref[i]), ref[i]]
    for i in pick:
        args += ["-label", "decoded: %s dB" % fmt(dec_dbs[i]), dec[i]]
    for k, i in enumerate(pick):
        args += ["-label", "|difference| x 8", diffs[k]]
    args += ["-tile", "%dx3" % len(pick), "-geometry", "+3+3", "-depth", "8",
             os.path.join(outdir, "quality-frames.png")]
    run(args)

    # The ladder: frames 0 and 200 (the flat disc and the settled drape),
    # cropped to the cloth and doubled, at coarser and coarser settings.
    w, h = b.a.width, b.a.height
    crops = {0: "%dx%d+%d+%d" % (w * 0.69, h * 0.30, w * 0.155, h * 0.14),
             200: "%dx%d+%d+%d" % (w * 0.53, h * 0.46, w * 0.234, h * 0.23)}
    refs = b.render(b.cloth, "ladder-original", "0,200")
    cells = {f: [("original", refs[k])] for k, f in enumerate(crops)}
    for rmse in LADDER_RMSE:
        _, got = b.coded("ladder-" + rmse, ["--rmse", rmse], "0,200")
        for k, f in enumerate(crops):
            db = psnrs([refs[k]], [got[k]])[0]
            cells[f].append(("--rmse %s: %s dB" % (rmse, fmt(db)), got[k]))
    parts = []
    for f in crops:
        args = montage() + ["-pointsize", str(max(9, w // 28))]
        for label, path in cells[f]:
            crop = os.path.join(b.work, "crop-%d-%s" % (f, os.path.basename(path)))
            run(["convert", path, "-crop", crops[f], "+repage", "-scale", "200%", crop])
            args += ["-label", "frame %d, %s" % (f, label), crop]
        parts.append(os.path.join(b.work, "ladder-%d.png" % f))
        run(args + ["-tile", "3x", "-geometry", "+3+3", parts[-1]])
    run(["convert"] + parts + ["-background", "white", "-gravity", "center", "-append",
                               "-depth", "8", os.path.join(outdir, "psnr-ladder.png")])


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshwave", required=True)
    p.add_argument("--plugin-path")
    p.add_argument("--workdir", default="tmp-decoded-psnr")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--threshold", type=float, default=THRESHOLD_DB)
    p.add_argument("--images")
    p.add_argument("--update-doc")
    a = p.parse_args(argv)
    if not shutil.which("gst-launch-1.0"):
        print("SKIP: no gst-launch-1.0")
        return 77
    shutil.rmtree(a.workdir, ignore_errors=True)
    os.makedirs(a.workdir)
    b = Bench(a)
    run([a.meshwave, "simulate", "cloth", "-o", b.cloth, "--frames", "400"])
    vertices = renderframes.Cache(b.cloth).vertices

    ref = b.render(b.cloth, "original")
    frames = [frame_of(x) for x in ref]
    cases = [("default profile, --rmse 1e-4 (default)", [], "pass"),
             ("paper profile, keep 10%", ["--profile", "paper", "--keep", "0.1"], None),
             ("paper profile, keep 1% (negative control)",
              ["--profile", "paper", "--keep", "0.01"], "fail")]
    rows, failures, dec_pngs = [], [], {}
    for label, args, expect in cases:
        name = "default" if not args else "paper-" + args[-1]
        bpfv, pngs = b.coded(name, args)
        dbs = psnrs(ref, pngs)
        rows.append((label, bpfv, dbs))
        dec_pngs[name] = (pngs, dbs)
        for f, db in zip(frames, dbs):
            verdict = ""
            if expect == "pass" and db < a.threshold:
                verdict = "FAIL (need >= %.1f)" % a.threshold
                failures.append("%s, frame %d: %s dB < %.1f" % (label, f, fmt(db), a.threshold))
            elif expect == "fail" and db >= a.threshold:
                verdict = "FAIL (the control must be < %.1f)" % a.threshold
                failures.append("%s, frame %d: %s dB >= %.1f: the test cannot tell"
                                % (label, f, fmt(db), a.threshold))
            print("%-45s frame %3d: %6s dB %s" % (label, f, fmt(db), verdict))
    text = table(frames, rows, a, vertices)
    print()
    print(text)
    if a.images:
        pngs, dbs = dec_pngs["default"]
        make_images(b, ref, pngs, dbs, a.images)
    if a.update_doc:
        paper_figures.update_doc(a.update_doc, BEGIN, END, text)
    if failures:
        print("FAILED (decoded pictures kept in %s/png):" % a.workdir)
        for f in failures:
            print("  " + f)
        return 1
    print("PASS: every default-profile frame >= %.1f dB, every keep-1%% frame below it"
          % a.threshold)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (RuntimeError, OSError, ValueError, paper_figures.Failure) as e:
        print("ERROR: %s" % e, file=sys.stderr)
        sys.exit(1)
