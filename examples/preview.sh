#!/bin/sh
# An animated preview of the codec: the cloth drape, original (left) next to
# decoded at the default quality (right), as a small WebM, plus a contact
# sheet of the decoded cloth over time.
#
#   examples/preview.sh [--build DIR] [--frames SPEC] [--fps N] [--size WxH] [OUTDIR]
#
# OUTDIR (default doc/images) gets cloth-preview.webm and
# cloth-decoded-sheet.png. SPEC picks the frames of the preview, as in
# renderframes.py (default 0:100: the cloth falls and drapes in its first
# 60 frames and then lies still until frame 399); --fps is the playback rate
# (default 10: the 25 fps simulation slowed down 2.5 times, so the fall can
# be followed). Both sides are rendered with one camera, fitted to the
# original's first frame, then put side by side with GStreamer's compositor
# and encoded with vp8enc ! webmmux. Needs the plugin with meshrender
# (--build DIR, default $MESHWAVE_BUILD or build/), gst-plugins-good and,
# for the sheet, ImageMagick's montage.
set -eu
src=$(cd "$(dirname "$0")/.." && pwd)
build=${MESHWAVE_BUILD:-$src/build}
frames=0:100
fps=10
size=320x240
out=$src/doc/images
while [ $# -gt 0 ]; do
    case $1 in
        --build) build=$2; shift 2 ;;
        --frames) frames=$2; shift 2 ;;
        --fps) fps=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        -h|--help) sed -n '2,/^set -eu/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        -*) echo "preview.sh: unknown option $1" >&2; exit 2 ;;
        *) out=$1; shift ;;
    esac
done
w=${size%x*} h=${size#*x}
mw=$build/tools/meshwave
plugin=$build/plugin
[ -x "$mw" ] || { echo "preview.sh: no $mw (build first, or --build DIR)" >&2; exit 1; }
mkdir -p "$out"
work=$(mktemp -d "${TMPDIR:-/tmp}/meshwave-preview.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM

echo "== simulate, encode (default profile), decode"
"$mw" simulate cloth -o "$work/cloth.pc2" --frames 400
"$mw" encode "$work/cloth.pc2" -o "$work/cloth.mwv"
"$mw" decode "$work/cloth.mwv" -o "$work/decoded.pc2"
# field KEY FORMAT: one number of the JSON object on stdin, formatted
field() {
    python3 -c 'import json, sys; print(sys.argv[2] % json.load(sys.stdin)[sys.argv[1]])' "$@"
}
bpfv=$("$mw" info "$work/cloth.mwv" --json | field bpfv %.2f)
rmse=$("$mw" compare "$work/cloth.pc2" "$work/decoded.pc2" --json | field rmse_diag %.1e)

echo "== render frames $frames of both, one camera"
render() {
    python3 "$src/examples/renderframes.py" "$1" -o "$work/png" --prefix "$2" \
        --frames "$3" --camera-from "$work/cloth.pc2" --topology "$work/cloth.obj" \
        --width "$w" --height "$h" --elevation 25 --distance 0.85 --plugin-path "$plugin"
}
render "$work/cloth.pc2" orig "$frames" > "$work/orig.list"
render "$work/decoded.pc2" dec "$frames" > "$work/dec.list"
# multifilesrc wants consecutive numbers: link the picked frames as 0, 1, ...
number() {
    i=0
    while read -r f; do
        ln -s "$f" "$work/png/$1$(printf %05d $i).png"
        i=$((i + 1))
    done
}
number o < "$work/orig.list"
number d < "$work/dec.list"
n=$((i - 1))

echo "== $out/cloth-preview.webm"
font="Sans $((h / 20))"
GST_PLUGIN_PATH=$plugin gst-launch-1.0 -q \
    compositor name=mix background=black sink_1::xpos="$w" ! videoconvert ! \
        vp8enc target-bitrate=400000 keyframe-max-dist=60 deadline=0 ! webmmux ! \
        filesink location="$out/cloth-preview.webm" \
    multifilesrc location="$work/png/o%05d.png" index=0 stop-index=$n \
        caps="image/png,framerate=$fps/1" ! pngdec ! videoconvert ! \
        textoverlay text="original" font-desc="$font" valignment=top halignment=left ! mix.sink_0 \
    multifilesrc location="$work/png/d%05d.png" index=0 stop-index=$n \
        caps="image/png,framerate=$fps/1" ! pngdec ! videoconvert ! \
        textoverlay text="decoded: $bpfv bpfv, RMSE/diag $rmse" font-desc="$font" \
            valignment=top halignment=left ! mix.sink_1

echo "== $out/cloth-decoded-sheet.png"
render "$work/decoded.pc2" sheet 0,10,20,30,40,60,100,399 > "$work/sheet.list"
set --
while read -r f; do
    k=$(basename "$f" .png | sed 's/^sheet-0*\(.\)/\1/')
    set -- "$@" -label "frame $k" "$f"
done < "$work/sheet.list"
# Labels need a font ImageMagick knows: DejaVu (fonts-dejavu-core) where it has it.
font=$(convert -list font 2>/dev/null | grep -q 'DejaVu-Sans$' && echo "-font DejaVu-Sans")
montage $font -pointsize $((h / 20)) "$@" -tile 4x -geometry +2+2 -depth 8 "$out/cloth-decoded-sheet.png"
ls -l "$out/cloth-preview.webm" "$out/cloth-decoded-sheet.png"
