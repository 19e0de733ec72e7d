#!/bin/sh
# A meshwave stream cut into self-contained segment files, served by a plain
# HTTP server and played with souphttpsrc: what a web cache can hold and
# hand to any number of viewers.
#
#   GST_PLUGIN_PATH=build/plugin examples/serve_segments.sh [DIR]
#
# multifilesink starts a file at every segment's KEY packet and writes the
# stream header (the caps' streamheader) first in each, so every file is a
# .mwv of its own: `meshwave decode --strategy play DIR/seg001.mwv` decodes
# it. The list of files is the playlist (DIR/playlist.txt); a viewer may
# start at any of them. PORT (default 8080) and VIDEOSINK (default
# autovideosink) can be set.
set -eu
dir=${1:-segments}
port=${PORT:-8080}
sink=${VIDEOSINK:-autovideosink}
mkdir -p "$dir"

# 8 s of cloth in segments of 25 frames (1 s each).
gst-launch-1.0 -q meshtestsrc pattern=cloth num-buffers=200 ! \
    meshwaveenc segment=25 ! \
    multifilesink next-file=key-frame min-keyframe-distance=0 \
        location="$dir/seg%03d.mwv"
(cd "$dir" && ls seg*.mwv > playlist.txt)

python3 -m http.server "$port" --bind 127.0.0.1 --directory "$dir" \
    >/dev/null 2>&1 &
server=$!
trap 'kill $server' EXIT
sleep 1

# A viewer who joins now: the newest whole segment, alone, over HTTP. (It
# keeps its stream time: the sink shows its first frame at that time.)
last=$(tail -n 1 "$dir/playlist.txt")
gst-launch-1.0 -q souphttpsrc location="http://127.0.0.1:$port/$last" ! \
    meshwaveparse ! meshwavedec ! meshrender ! videoconvert ! $sink

# A viewer from the start: every segment of the playlist, each one fetched
# over HTTP by souphttpsrc, one pipeline a segment.
for seg in $(cat "$dir/playlist.txt"); do
    gst-launch-1.0 -q souphttpsrc location="http://127.0.0.1:$port/$seg" ! \
        meshwaveparse ! meshwavedec ! meshrender ! videoconvert ! \
        $sink
done
