#!/bin/sh
# Pictures of what packet loss does: the cloth sent through rtpmeshwavepay,
# RTP packets dropped at random (identity drop-probability) at 0, 1, 5 and
# 20%, depayloaded and decoded; frame 30 (mid-drape) of each, rendered with
# the original's camera, in a labelled montage with its RMSE/diag.
#
#   examples/loss_pictures.sh OUTDIR [BUILD]
# The drops are random, so every run differs; doc/rtp.md has the measured
# statistics over many seeds.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=$1
build=${2:-$here/../build}
export GST_PLUGIN_PATH=$build/plugin
mw=$build/tools/meshwave
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$mw simulate cloth -o "$tmp/cloth.pc2" --frames 100
labels=""
for loss in 0 1 5 20; do
    p=$(python3 -c "print($loss / 100)")
    gst-launch-1.0 -q filesrc location="$tmp/cloth.pc2" ! meshcacheparse topology-location="$tmp/cloth.obj" ! \
        meshwaveenc segment=25 packet-size=1000 ! rtpmeshwavepay mtu=1400 ! \
        identity drop-probability="$p" ! \
        "application/x-rtp,media=application,clock-rate=90000,encoding-name=X-MESHWAVE" ! \
        rtpmeshwavedepay ! meshwavedec ! meshcacheenc ! filesink location="$tmp/loss$loss.pc2"
    cp "$tmp/cloth.obj" "$tmp/loss$loss.obj"
    err=$($mw compare "$tmp/cloth.pc2" "$tmp/loss$loss.pc2" --json |
          python3 -c "import json,sys; d=json.load(sys.stdin); print('%.1e' % d['rmse_diag'])")
    python3 "$here/renderframes.py" "$tmp/loss$loss.pc2" -o "$tmp" --frames 30 \
        --camera-from "$tmp/cloth.pc2" --prefix "loss$loss" --width 320 --height 240 \
        --plugin-path "$build/plugin" >/dev/null
    cp "$tmp/loss$loss-0030.png" "$out/loss-$loss.png"
    labels="$labels -label '$loss% loss, RMSE/diag $err' $out/loss-$loss.png"
done
# Labels need a font ImageMagick knows: DejaVu (fonts-dejavu-core) where it has it.
font=$(convert -list font 2>/dev/null | grep -q 'DejaVu-Sans$' && echo "-font DejaVu-Sans")
eval montage $font $labels -tile 4x -geometry +2+2 "$out/loss-montage.png"
echo "$out/loss-montage.png"
