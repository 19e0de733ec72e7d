#!/usr/bin/env python3
"""Rate-distortion plot from meshwave-bench --json: bpfv against KG error.

One panel per input, one curve per codec, both axes logarithmic. Lossless
codecs (KG = 0) cannot sit on a log axis; they are drawn as a vertical line
at their bpfv. With --speed, decode speed takes the place of the error, so
that size and speed show at once (lossless codecs are points then). Needs
matplotlib (Debian: python3-matplotlib).

    python3 tools/bench/plot_rd.py bench.json -o rd.svg [-o rd.png] [--speed]
"""
import argparse
import json
import math
import sys


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def finite(x):
    return isinstance(x, (int, float)) and math.isfinite(x)


def curves(inp, x_key, y_key="kg"):
    """({codec: [(bpfv, y, setting)]}, {codec: bpfv}): lossy, lossless (by
    KG; with another y every codec is a curve)."""
    out, lossless = {}, {}
    for r in inp["results"]:
        if not r.get("ok"):
            continue
        x, kg, y = r.get(x_key), r.get("kg"), r.get(y_key)
        if not finite(x) or not finite(kg) or not finite(y):
            continue
        if y_key == "kg" and (r.get("lossless") or kg <= 0):
            lossless[r["codec"]] = x
            continue
        out.setdefault(r["codec"], []).append((x, y, r.get("setting", "")))
    # Points stay in sweep order (the order of the JSON), so that a curve
    # follows its setting even where the rate is not monotone in it.
    return out, lossless


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", help="the file meshwave-bench --json wrote")
    ap.add_argument("-o", "--output", action="append", required=True,
                    help="an .svg or .png to write (repeatable)")
    ap.add_argument("--all-bytes", action="store_true",
                    help="plot bpfv counting every byte (topology included)")
    ap.add_argument("--bounds", action="store_true",
                    help="draw the KG bounds of the summary table (1%%, 0.3%%, 0.1%%)")
    ap.add_argument("--speed", action="store_true",
                    help="plot decode speed (M vertex-frames/s) instead of the error")
    args = ap.parse_args(argv)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    except ImportError:
        sys.stderr.write("plot_rd.py: matplotlib is not installed "
                         "(Debian: apt-get install python3-matplotlib)\n")
        return 2

    data = load(args.json)
    inputs = data.get("inputs", [])
    if not inputs:
        sys.stderr.write("plot_rd.py: no inputs in %s\n" % args.json)
        return 1
    x_key = "bpfv_all" if args.all_bytes else "bpfv"

    codec_names = []
    for inp in inputs:
        for r in inp["results"]:
            if r["codec"] not in codec_names:
                codec_names.append(r["codec"])
    cmap = plt.get_cmap("tab10")
    colour = {c: cmap(i % 10) for i, c in enumerate(codec_names)}
    markers = "os^vD<>ph*"
    marker = {c: markers[i % len(markers)] for i, c in enumerate(codec_names)}

    n = len(inputs)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 4.8 * rows), squeeze=False)
    for i, inp in enumerate(inputs):
        ax = axes[i // cols][i % cols]
        lossy, lossless = curves(inp, x_key, "dec_mvfps" if args.speed else "kg")
        for codec in codec_names:
            pts = lossy.get(codec)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=marker[codec],
                        markersize=4, linewidth=1.2, color=colour[codec], label=codec)
        for codec, x in lossless.items():
            ax.axvline(x, linestyle=":", color=colour[codec],
                       label="%s (lossless, %.1f)" % (codec, x))
        if args.bounds and not args.speed:
            for b in data.get("kg_bounds", [1, 0.3, 0.1]):
                ax.axhline(b, linestyle="--", linewidth=0.6, color="0.6")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1, 2, 5)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("bits per vertex per frame (%s)" %
                      ("all bytes" if args.all_bytes else "positions only"))
        ax.set_ylabel(("decode M vertex-frames/s, %s" %
                       ("one thread" if data.get("threads", 1) == 1
                        else "meshwave on %s threads" % data["threads"]))
                      if args.speed else "KG error (%)")
        ax.set_title("%s: %d vertices, %d frames" % (inp["name"], inp["vertices"],
                                                     inp["frames"]))
        ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
        ax.legend(fontsize=7, loc="best")
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].set_visible(False)
    fig.suptitle("meshwave-bench %s (%s)" % ("decode speed against size" if args.speed
                                             else "rate-distortion", data.get("machine", "")),
                 fontsize=9)
    fig.tight_layout()
    for out in args.output:
        fig.savefig(out)
        print("wrote", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
