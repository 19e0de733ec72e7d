#!/bin/sh
# Stock GStreamer tools on meshwave files, as a new user runs them:
# gst-discoverer-1.0 and gst-play-1.0, playbin, playbin3, uridecodebin and
# decodebin without caps, on a .mwv and on a .pc2 (and an .mdd) with NAME.obj
# beside it; a point cache without one warns; a .mwv written through a tee
# is valid. Video goes to fakesink.
# usage: playback.sh MESHWAVE_CLI DATA_DIR WORK_DIR
# (GST_PLUGIN_PATH and GST_REGISTRY come from the environment.)
set -u
. "$(dirname "$0")/script_common.sh"
cli=$1
data=$2
work=$3
status=0

for tool in gst-launch-1.0 gst-play-1.0 gst-discoverer-1.0; do
  if ! command -v $tool >/dev/null 2>&1; then
    echo "FAIL: $tool not found (Debian: gstreamer1.0-tools, gstreamer1.0-plugins-base-apps)"
    exit 1
  fi
done

rm -rf "$work"
mkdir -p "$work/cache" "$work/bare"
cd "$work" || exit 1

# Runs a gst-launch-1.0 line; it must exit 0 and post no ERROR.
launch () {
  if ! timeout 300 gst-launch-1.0 "$@" >out.txt 2>&1; then
    fail "gst-launch-1.0 $*"
    return 1
  fi
  return 0
}

# The files: a 4 s stream, and the cow cache with NAME.obj beside it.
launch meshtestsrc num-buffers=100 ! meshwaveenc segment=25 ! \
  filesink location=clip.mwv || exit 1
cp "$data/cow.pc2" cache/cow.pc2
cp "$data/cow.obj" cache/cow.obj
cp "$data/cow.pc2" bare/cow.pc2
launch filesrc location=cache/cow.pc2 ! meshcacheparse ! \
  meshcacheenc format=mdd ! filesink location=cache/cowmdd.mdd || exit 1
cp cache/cow.obj cache/cowmdd.obj

# gst-discoverer-1.0: a video stream with the file's duration.
discover () {
  file=$1 duration=$2
  timeout 300 gst-discoverer-1.0 "$file" >out.txt 2>&1
  if grep -qi "missing\|error" out.txt; then
    fail "gst-discoverer-1.0 $file: missing plugin or error"
  elif ! grep -q "Duration: $duration" out.txt; then
    fail "gst-discoverer-1.0 $file: no duration $duration"
  elif ! grep -q "video #" out.txt; then
    fail "gst-discoverer-1.0 $file: no video stream"
  else
    echo "ok: gst-discoverer-1.0 $file: $duration, video"
  fi
}
discover clip.mwv 0:00:04.000000000
discover cache/cow.pc2 0:00:08.160000000
discover cache/cowmdd.mdd 0:00:08.160000000

# gst-play-1.0 prints errors and "Missing" but exits 0: read what it says.
play () {
  file=$1
  timeout 300 gst-play-1.0 --no-interactive --videosink=fakesink "$file" \
    >out.txt 2>&1
  if grep -qi "missing\|error\|could not" out.txt; then
    fail "gst-play-1.0 $file"
  elif ! grep -q "Reached end of play list" out.txt; then
    fail "gst-play-1.0 $file: did not reach the end"
  else
    echo "ok: gst-play-1.0 $file"
  fi
}
play clip.mwv
play cache/cow.pc2

for file in clip.mwv cache/cow.pc2; do
  uri="file://$work/$file"
  launch playbin uri="$uri" video-sink=fakesink audio-sink=fakesink \
    && echo "ok: playbin $file"
  # decodebin3 plugs one decoder and fakesink takes anything: the converter
  # to I420 makes sure that video, not meshes, reaches the sink.
  launch playbin3 uri="$uri" \
    video-sink="videoconvert ! video/x-raw,format=I420 ! fakesink" \
    audio-sink=fakesink && echo "ok: playbin3 $file"
  launch uridecodebin uri="$uri" ! videoconvert ! fakesink \
    && echo "ok: uridecodebin $file"
  launch filesrc location="$file" ! decodebin ! videoconvert ! fakesink \
    && echo "ok: decodebin $file"
done

# The doc's examples behind a file, with fakesink for the display: decodebin
# kept at the meshes, and another rate through videorate.
launch filesrc location=clip.mwv ! decodebin caps=model/x-raw-mesh ! \
  meshrender wireframe=true ! videoconvert ! fakesink \
  && echo "ok: decodebin caps=model/x-raw-mesh ! meshrender"
launch filesrc location=clip.mwv ! decodebin caps=model/x-raw-mesh ! \
  meshrender ! videorate ! video/x-raw,framerate=50/1 ! fakesink \
  && echo "ok: meshrender ! videorate ! framerate=50/1"

# NAME.obj beside the cache gives the triangles; without it, a warning.
if launch -v filesrc location=cache/cow.pc2 ! meshcacheparse ! fakesink; then
  if grep -q "triangles=(int)5804" out.txt; then
    echo "ok: meshcacheparse found cow.obj beside cow.pc2"
  else
    fail "meshcacheparse did not read cow.obj beside cow.pc2"
  fi
fi
if launch filesrc location=bare/cow.pc2 ! meshcacheparse ! fakesink; then
  if grep -q "WARNING.*No topology" out.txt; then
    echo "ok: meshcacheparse without an OBJ warns"
  else
    fail "meshcacheparse without an OBJ did not warn"
  fi
fi

# A tee to a file and a decoder: the file is a valid .mwv, from the encoder
# and from the parser.
launch meshtestsrc num-buffers=100 ! meshwaveenc segment=25 ! tee name=t \
  t. ! queue ! filesink location=tee-enc.mwv t. ! queue ! meshwavedec ! fakesink
launch filesrc location=clip.mwv ! meshwaveparse ! tee name=t \
  t. ! queue ! filesink location=tee-parse.mwv t. ! queue ! meshwavedec ! fakesink
for file in tee-enc.mwv tee-parse.mwv; do
  if "$cli" info "$file" >out.txt 2>&1; then
    echo "ok: meshwave info $file"
  else
    fail "meshwave info $file: the file written through a tee is invalid"
  fi
done

exit $status
