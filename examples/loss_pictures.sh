#!/bin/sh
# Pictures of what packet loss does: a sequence sent through
# rtpmeshwavepay, RTP packets dropped at random (identity drop-probability)
# at 0, 1, 5 and 20%, depayloaded and decoded; one frame of each, rendered
# with the original's camera at that frame, in a labelled montage.
#
#   examples/loss_pictures.sh OUTDIR [BUILD] [walk]
# Without "walk": the cloth, frame 30 (mid-drape), labelled with RMSE/diag:
# OUTDIR/loss-montage.png. With "walk": the cow of ../shared/data (or
# $MESHWAVE_DATA) carried along x by six times its length over its frames,
# frame 150, the header in the caps as over a lossy link (doc/rtp.md §9.2),
# labelled with KG: OUTDIR/loss-walk-montage.png.
# The drops are random, so every run differs; doc/rtp.md has the measured
# statistics over many seeds.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=$1
build=${2:-$here/../build}
seq=${3:-cloth}
export GST_PLUGIN_PATH=$build/plugin
mw=$build/tools/meshwave
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [ "$seq" = walk ]; then
    data=${MESHWAVE_DATA:-$here/../../shared/data}
    frame=150
    name=loss-walk
    pay="config-in-caps=true"
    metric=kg
    # The walk, and the original frame alone (its camera).
    python3 - "$data/cow.pc2" "$tmp/src.pc2" "$tmp/ref.pc2" $frame <<'PY'
import array, struct, sys
src, walk, ref, frame = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
data = open(src, "rb").read()
nv, nf = struct.unpack_from("<i", data, 16)[0], struct.unpack_from("<i", data, 28)[0]
pos = array.array("f", data[32:32 + nv * nf * 12])
xs = pos[0:nv * 3:3]
length = max(xs) - min(xs)
for f in range(nf):
    dx = 6.0 * length * f / (nf - 1)
    for i in range(f * nv * 3, (f + 1) * nv * 3, 3):
        pos[i] += dx
open(walk, "wb").write(data[:32] + pos.tobytes())
one = bytearray(data[:32])
struct.pack_into("<i", one, 28, 1)
open(ref, "wb").write(bytes(one) + pos[frame * nv * 3:(frame + 1) * nv * 3].tobytes())
PY
    cp "$data/cow.obj" "$tmp/src.obj"
    cp "$data/cow.obj" "$tmp/ref.obj"
    camera="$tmp/ref.pc2"
else
    frame=30
    name=loss
    pay=""
    metric=rmse_diag
    $mw simulate cloth -o "$tmp/src.pc2" --frames 100
    camera="$tmp/src.pc2"
fi
labels=""
for loss in 0 1 5 20; do
    p=$(python3 -c "print($loss / 100)")
    gst-launch-1.0 -q filesrc location="$tmp/src.pc2" ! meshcacheparse topology-location="$tmp/src.obj" ! \
        meshwaveenc segment=25 packet-size=1000 ! rtpmeshwavepay mtu=1400 $pay ! \
        identity drop-probability="$p" ! \
        "application/x-rtp,media=application,clock-rate=90000,encoding-name=X-MESHWAVE" ! \
        rtpmeshwavedepay ! meshwavedec ! meshcacheenc ! filesink location="$tmp/loss$loss.pc2"
    cp "$tmp/src.obj" "$tmp/loss$loss.obj"
    err=$($mw compare "$tmp/src.pc2" "$tmp/loss$loss.pc2" --json |
          python3 -c "import json,sys; d=json.load(sys.stdin); print('%.3g' % d['$metric'])")
    python3 "$here/renderframes.py" "$tmp/loss$loss.pc2" -o "$tmp" --frames $frame \
        --camera-from "$camera" --prefix "loss$loss" --width 320 --height 240 \
        --plugin-path "$build/plugin" >/dev/null
    cp "$tmp/loss$loss-$(printf %04d $frame).png" "$out/$name-$loss.png"
    if [ $metric = kg ]; then
        label="$loss% loss, KG $err%"
    else
        label="$loss% loss, RMSE/diag $err"
    fi
    labels="$labels -label '$label' $out/$name-$loss.png"
done
# Labels need a font ImageMagick knows: DejaVu (fonts-dejavu-core) where it has it.
font=$(convert -list font 2>/dev/null | grep -q 'DejaVu-Sans$' && echo "-font DejaVu-Sans")
eval montage $font $labels -tile 4x -geometry +2+2 "$out/$name-montage.png"
echo "$out/$name-montage.png"
