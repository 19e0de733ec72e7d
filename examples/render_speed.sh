#!/bin/sh
# meshrender's speed: frames per second rendered offscreen (OSMesa,
# llvmpipe) at 640x480 and 1280x720 for the cloth, cow, horse-gallop and a
# 200k-triangle synthetic wave. Decoding of the PC2 is included but costs
# little next to rendering. Prints a Markdown table.
#
#   examples/render_speed.sh [BUILD] [DATA]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
data=${2:-$here/../../shared/data}
export GST_PLUGIN_PATH=$build/plugin
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mw=$build/tools/meshwave
$mw simulate cloth -o "$tmp/cloth.pc2" --frames 200
$mw simulate wave -o "$tmp/wave.pc2" --frames 60 --resolution 100000

fps() { # file topology width height
    python3 - "$@" <<'PY'
import subprocess, sys, time
f, topo, w, h = sys.argv[1:5]
best = None
for _ in range(3):
    t = time.monotonic()
    subprocess.run(["gst-launch-1.0", "-q", "filesrc", "location=" + f, "!", "meshcacheparse",
                    "topology-location=" + topo, "!", "meshrender", "width=" + w, "height=" + h, "!",
                    "fakesink", "sync=false"], check=True)
    d = time.monotonic() - t
    best = d if best is None or d < best else best
print(best)
PY
}
echo "| mesh | triangles | frames | 640x480 fps | 1280x720 fps |"
echo "|---|---:|---:|---:|---:|"
for case in "cloth:$tmp/cloth.pc2:$tmp/cloth.obj" "cow:$data/cow.pc2:$data/cow.obj" \
            "horse-gallop:$data/horse-gallop.pc2:$data/horse-gallop.obj" "wave 100k:$tmp/wave.pc2:$tmp/wave.obj"; do
    name=${case%%:*}; rest=${case#*:}; f=${rest%%:*}; topo=${rest#*:}
    [ -f "$f" ] || continue
    info=$($mw compare "$f" "$f" --topology "$topo" --json)
    frames=$(echo "$info" | python3 -c "import json,sys; print(json.load(sys.stdin)['frames'])")
    tris=$(grep -c '^f ' "$topo")
    a=$(fps "$f" "$topo" 640 480); b=$(fps "$f" "$topo" 1280 720)
    python3 -c "import sys; n=int(sys.argv[1]); print('| %s | %s | %d | %.0f | %.0f |' % (sys.argv[2], sys.argv[3], n, n/float(sys.argv[4]), n/float(sys.argv[5])))" "$frames" "$name" "$tris" "$a" "$b"
done
