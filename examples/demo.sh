#!/bin/sh
# The end-to-end demo on built-in data: simulate the paper's cloth drape,
# encode it, look at the stream, decode it, measure the error, decode what
# a receiver holding only half of the stream could show, and (with the
# GStreamer plugin) render decoded frames offscreen to PNG and a contact sheet.
# Everything goes to build/demo/.
set -eu
cd "$(dirname "$0")/.."

[ -f build/build.ninja ] || meson setup build >/dev/null
ninja -C build >/dev/null
mw=build/tools/meshwave
out=build/demo
rm -rf "$out"
mkdir -p "$out"

echo "== simulate: the cloth drape, 400 frames"
$mw simulate cloth -o "$out/cloth.pc2" --frames 400
echo "== encode at the default quality (RMS error 1e-4 of the bounding box diagonal)"
$mw encode "$out/cloth.pc2" -o "$out/cloth.mwv"
$mw info "$out/cloth.mwv"
echo "== decode and compare with the original"
$mw decode "$out/cloth.mwv" -o "$out/decoded.pc2"
$mw compare "$out/cloth.pc2" "$out/decoded.pc2"
echo "== the paper profile at its published setting (keep 10% of the coefficients)"
$mw encode "$out/cloth.pc2" -o "$out/cloth-paper.mwv" --profile paper --keep 0.1
$mw info "$out/cloth-paper.mwv"
$mw decode "$out/cloth-paper.mwv" -o "$out/decoded-paper.pc2"
$mw compare "$out/cloth.pc2" "$out/decoded-paper.pc2"

half=$(( $(wc -c < "$out/cloth.mwv") / 2 ))
echo "== a receiver holding the first $half bytes: complete frames only (wait), every frame (play)"
$mw decode "$out/cloth.mwv" -o "$out/half-wait.pc2" --truncate "$half" --strategy wait
$mw decode "$out/cloth.mwv" -o "$out/half-play.pc2" --truncate "$half" --strategy play
$mw info "$out/cloth.mwv" --json > "$out/info.json"

plugin=build/plugin
if [ -f "$plugin/libgstmeshwave.so" ] && gst-inspect-1.0 --gst-plugin-path="$plugin" meshrender >/dev/null 2>&1; then
    echo "== render decoded frames offscreen (OSMesa) to $out/frames/"
    mkdir -p "$out/frames"
    GST_PLUGIN_PATH="$plugin" gst-launch-1.0 -q \
        filesrc location="$out/decoded.pc2" ! meshcacheparse topology-location="$out/decoded.obj" ! \
        meshrender width=320 height=240 grid=cylinder ! videoconvert ! pngenc ! \
        multifilesink location="$out/frames/frame%04d.png"
    if command -v montage >/dev/null 2>&1; then
        set -- "$out"/frames/frame0[0-3][05]0.png
        montage "$@" -tile 4x -geometry +2+2 "$out/contact-sheet.png"
        echo "contact sheet: $out/contact-sheet.png"
    fi
fi
echo "== done: see $out/"
