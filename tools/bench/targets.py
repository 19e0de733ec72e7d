#!/usr/bin/env python3
"""meshwave against its peers, from a meshwave-bench --json file.

For each input and each KG bound (0.3% and 0.1%): meshwave's smallest
configuration reaching the bound against the best peer's (bpfv ratio), the
stall-free bandwidth of that configuration against the best per-frame
peer's at the same bound, and its speeds and memory; then meshwave's
figures at rmse 1e-4. doc/results.md quotes these lines.

    /usr/bin/python3 tools/bench/targets.py bench.json
"""
import json
import sys

# Per-frame peers: each frame is decodable on its own bytes (doc/bench.md).
PER_FRAME = ("zstd", "meshopt+zstd spatial", "meshopt+zstd temporal", "draco")
PEERS = PER_FRAME + ("zfp",)
MESHWAVE = ("meshwave", "meshwave-effort1")


def smallest(results, codec, bound):
    ok = [r for r in results if r["ok"] and r["codec"] == codec and r["kg"] <= bound]
    return min(ok, key=lambda r: r["bpfv"]) if ok else None


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: targets.py BENCH.json")
    with open(sys.argv[1]) as f:
        data = json.load(f)
    for inp in data["inputs"]:
        res = inp["results"]
        print("==", inp["name"])
        for bound in (0.3, 0.1):
            peers = [p for p in (smallest(res, k, bound) for k in PEERS) if p]
            streams = [p for p in (smallest(res, k, bound) for k in PER_FRAME) if p]
            for codec in MESHWAVE:
                m = smallest(res, codec, bound)
                if not m or not peers:
                    print(f"KG<={bound}% {codec}: no configuration reaches the bound")
                    continue
                bp = min(peers, key=lambda r: r["bpfv"])
                line = (f"KG<={bound}% {codec:17s} {m['setting']:14s} bpfv {m['bpfv']:.3f} / "
                        f"{bp['codec']} {bp['setting']} {bp['bpfv']:.3f} = "
                        f"{m['bpfv'] / bp['bpfv']:.3f}")
                if streams:
                    bs = min(streams, key=lambda r: r["stallfree_kbps"])
                    line += (f"; stall-free {m['stallfree_kbps']:.0f} / {bs['codec']} "
                             f"{bs['setting']} {bs['stallfree_kbps']:.0f} = "
                             f"{m['stallfree_kbps'] / bs['stallfree_kbps']:.2f}")
                line += (f"; frame 0 after {m['first_frame_bytes']} B; enc "
                         f"{m['enc_mvfps']:.2f} dec {m['dec_mvfps']:.1f} MVF/s; +MiB enc "
                         f"{m['enc_mem_mib']:.0f} dec {m['dec_mem_mib']:.0f}")
                print(line)
        for r in res:
            if r["codec"] in MESHWAVE and r["setting"] == "rmse=0.0001":
                print(f"  {r['codec']} at rmse 1e-4: bpfv {r['bpfv']:.3f} KG {r['kg']:.4f}% "
                      f"enc {r['enc_mvfps']:.2f} dec {r['dec_mvfps']:.1f} MVF/s, peak "
                      f"{r['peak_rss_mib']:.0f} MiB (enc +{r['enc_mem_mib']:.0f}, dec "
                      f"+{r['dec_mem_mib']:.0f}), stall-free {r['stallfree_kbps']:.0f} kbit/s")


if __name__ == "__main__":
    main()
