#!/bin/sh
# The figure of doc/formats.md: an MD2 character from assimp-testmodels,
# baked, encoded (default settings), decoded and rendered by meshrender next
# to the baked original, with the stream's bpfv and the error.
# usage: examples/scene_figure.sh [BUILD [OUTDIR]]   (default build, doc/images)
set -eu
B=${1:-build}
OUT=${2:-doc/images}
ASSET=/usr/share/assimp/models/MD2/faerie.md2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
MW=$B/tools/meshwave
"$MW" convert "$ASSET" -o "$W/baked.pc2"
"$MW" encode "$W/baked.pc2" -o "$W/baked.mwv"
"$MW" decode "$W/baked.mwv" -o "$W/dec.pc2"
"$MW" compare "$W/baked.pc2" "$W/dec.pc2" --json >"$W/cmp.json"
BPFV=$("$MW" info "$W/baked.mwv" --json | python3 -c 'import json,sys; print("%.2f" % json.load(sys.stdin)["bpfv"])')
ERR=$(python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print("%.1e" % j["rmse_diag"])' "$W/cmp.json")
FRAMES=0,40,80
for side in baked dec; do
    python3 examples/renderframes.py "$W/$side.pc2" -o "$W/png" --prefix "$side" \
        --frames "$FRAMES" --camera-from "$W/baked.pc2" --topology "$W/baked.obj" \
        --width 320 --height 240 --plugin-path "$B/plugin"
done
montage -font DejaVu-Sans -pointsize 13 \
    -label 'baked, frame 0' "$W/png/baked-0000.png" -label 'baked, frame 40' "$W/png/baked-0040.png" \
    -label 'baked, frame 80' "$W/png/baked-0080.png" \
    -label "decoded, frame 0" "$W/png/dec-0000.png" -label "decoded, frame 40" "$W/png/dec-0040.png" \
    -label "decoded, frame 80" "$W/png/dec-0080.png" \
    -tile 3x2 -geometry +4+4 -title "faerie.md2 through Assimp: $BPFV bpfv, RMSE/diagonal $ERR" \
    "$OUT/scene-faerie.png"
echo "$OUT/scene-faerie.png: $BPFV bpfv, rmse/diag $ERR"
