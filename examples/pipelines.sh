#!/bin/sh
# The gst-launch-1.0 lines of the README's "Pipelines" section, runnable:
#
#   examples/pipelines.sh [OUTDIR]        # every pipeline, small, into OUTDIR
#   examples/pipelines.sh OUTDIR NAME...  # only those
#
# tests/meson.build runs it (suite "examples"), so the lines cannot rot.
# Each pipeline is written here exactly as a user would type it; only the
# frame counts are small.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
: "${GST_PLUGIN_PATH:=${MESHWAVE_BUILD:-$here/../build}/plugin}"
export GST_PLUGIN_PATH
out=${1:-${MESHWAVE_BUILD:-$here/../build}/pipelines}
[ $# -gt 0 ] && shift
mkdir -p "$out"
cd "$out"
run() { echo "+ gst-launch-1.0 $*"; gst-launch-1.0 -q "$@"; }

# Simulate the cloth and store it as a point cache.
simulate() {
    run meshtestsrc pattern=cloth num-buffers=100 ! meshcacheenc topology-location=cloth.obj ! \
        filesink location=cloth.pc2
}
# Compress a point cache (topology from an OBJ) into a .mwv file.
encode() {
    run filesrc location=cloth.pc2 ! meshcacheparse topology-location=cloth.obj ! \
        meshwaveenc rmse=1e-4 ! filesink location=cloth.mwv
}
# Decode a .mwv file back to a point cache.
decode() {
    run filesrc location=cloth.mwv ! meshwaveparse ! meshwavedec ! meshcacheenc ! \
        filesink location=decoded.pc2
}
# The same, letting decodebin find the parser and decoder from the typefinder.
decodebin() {
    run filesrc location=cloth.mwv ! decodebin caps=model/x-raw-mesh ! meshcacheenc ! \
        filesink location=decodebin.pc2
}
# Render decoded frames offscreen (OSMesa: no display, no GPU) to PNG files.
render() {
    run filesrc location=cloth.mwv ! meshwaveparse ! meshwavedec ! \
        meshrender width=320 height=240 grid=cylinder ! videoconvert ! pngenc ! \
        multifilesink location=frame%04d.png
}
# Render to a WebM video.
webm() {
    run filesrc location=cloth.mwv ! meshwaveparse ! meshwavedec ! \
        meshrender width=320 height=240 ! videoconvert ! vp8enc deadline=1 ! webmmux ! \
        filesink location=cloth.webm
}
# An OBJ sequence (one file per frame) in, compressed out.
objsequence() {
    mkdir -p objs
    "${MESHWAVE_BUILD:-$here/../build}/tools/meshwave" convert cloth.pc2 -o objs/%04d.obj
    run multifilesrc location=objs/%04d.obj caps=text/plain ! objparse ! meshwaveenc ! \
        filesink location=objs.mwv
}
# Live: simulate, encode in segments of 25 frames, decode with the "play"
# strategy (frames go out on time whatever has arrived) and render.
live() {
    run meshtestsrc pattern=cloth is-live=true num-buffers=50 ! meshwaveenc segment=25 ! \
        meshwavedec strategy=play ! meshrender ! fakesink sync=true
}

all="simulate encode decode decodebin render webm objsequence live"
for name in ${*:-$all}; do
    $name
done
echo "pipelines done in $out"
