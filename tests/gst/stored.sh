#!/bin/sh
# Stored and served output through the caps' streamheader:
# - multifilesink next-file=key-frame after meshwaveenc, and after
#   meshwaveparse, writes one file a segment, each a .mwv of its own that
#   the CLI decodes alone, its segment's frames equal to the whole stream's;
# - tcpserversink serves viewers who join at any time, each from a segment
#   start, with the header first;
# - examples/serve_segments.sh (segment files over python3 -m http.server,
#   played by souphttpsrc) runs.
# usage: stored.sh MESHWAVE_CLI SOURCE_DIR WORK_DIR
# (GST_PLUGIN_PATH and GST_REGISTRY come from the environment.)
set -u
. "$(dirname "$0")/script_common.sh"
cli=$1
src=$2
work=$3
status=0
rm -rf "$work"
mkdir -p "$work/enc" "$work/parse"
cd "$work" || exit 1

# Frames first..last (counted from 0) of two PC2 files are equal.
same_frames () {
  python3 - "$1" "$2" "$3" "$4" <<'EOF'
import struct, sys
def frames(path):
    d = open(path, "rb").read()
    nv, n = struct.unpack("<ii", d[16:20] + d[28:32])
    size = nv * 12
    return [d[32 + i * size:32 + (i + 1) * size] for i in range(n)]
a, b = frames(sys.argv[1]), frames(sys.argv[2])
first, last = int(sys.argv[3]), int(sys.argv[4])
sys.exit(0 if all(a[f] == b[f] for f in range(first, last + 1)) else 1)
EOF
}

# The first frame a partial stream holds: the CLI names what is missing.
first_frame () {
  if "$cli" decode --strategy play "$1" -o "$2" >out.txt 2>&1; then
    sed -n 's/.*frames 0-\([0-9]*\) are missing.*/\1/p' out.txt | \
      awk '{ print $1 + 1; found = 1 } END { if (!found) print 0 }'
  else
    echo fail
  fi
}

timeout 120 gst-launch-1.0 -q meshtestsrc num-buffers=100 ! \
  meshwaveenc segment=25 ! filesink location=whole.mwv >out.txt 2>&1 \
  || fail "encode whole.mwv"
"$cli" decode whole.mwv -o whole.pc2 >out.txt 2>&1 || fail "decode whole.mwv"

# One file a segment, from the encoder and from the parser.
timeout 120 gst-launch-1.0 -q meshtestsrc num-buffers=100 ! \
  meshwaveenc segment=25 ! multifilesink next-file=key-frame \
  min-keyframe-distance=0 location=enc/seg%03d.mwv >out.txt 2>&1 \
  || fail "meshwaveenc ! multifilesink"
timeout 120 gst-launch-1.0 -q filesrc location=whole.mwv ! meshwaveparse ! \
  multifilesink next-file=key-frame min-keyframe-distance=0 \
  location=parse/seg%03d.mwv >out.txt 2>&1 \
  || fail "meshwaveparse ! multifilesink"
for via in enc parse; do
  n=$(ls $via/seg*.mwv 2>/dev/null | wc -l)
  if [ "$n" -ne 4 ]; then
    fail "$via: $n segment files, expected 4"
    continue
  fi
  k=0
  for f in $via/seg*.mwv; do
    if ! "$cli" info "$f" >out.txt 2>&1; then
      fail "$f does not start with the stream header"
    elif [ "$(first_frame "$f" "$f.pc2")" != $((k * 25)) ]; then
      fail "$f does not decode alone from frame $((k * 25))"
    elif ! same_frames "$f.pc2" whole.pc2 $((k * 25)) $((k * 25 + 24)); then
      fail "$f: its frames differ from the whole stream's"
    else
      echo "ok: $f decodes alone, frames $((k * 25))-$((k * 25 + 24))"
    fi
    k=$((k + 1))
  done
done

# tcpserversink: a viewer joins after 1 s, another after 3.5 s; each gets the
# header, then the stream from the next segment start.
port=$((42000 + $$ % 4000))
timeout 60 gst-launch-1.0 -q meshtestsrc is-live=true num-buffers=150 ! \
  meshwaveenc segment=25 ! tcpserversink host=127.0.0.1 port=$port \
  sync-method=next-keyframe >server.txt 2>&1 &
server=$!
sleep 1
timeout 60 gst-launch-1.0 -q tcpclientsrc host=127.0.0.1 port=$port ! \
  filesink location=viewer1.mwv >viewer1.txt 2>&1 &
viewer1=$!
sleep 2.5
timeout 60 gst-launch-1.0 -q tcpclientsrc host=127.0.0.1 port=$port ! \
  filesink location=viewer2.mwv >viewer2.txt 2>&1
wait $viewer1
wait $server || fail "tcpserversink pipeline"
f1=$(first_frame viewer1.mwv viewer1.pc2)
f2=$(first_frame viewer2.mwv viewer2.pc2)
if [ "$f1" = fail ] || [ "$f2" = fail ]; then
  fail "a viewer's stream does not decode ($f1, $f2)"
elif [ $((f1 % 25)) -ne 0 ] || [ $((f2 % 25)) -ne 0 ] || [ "$f2" -le "$f1" ]; then
  fail "viewers start at frames $f1 and $f2, not at segment starts"
elif ! same_frames viewer1.pc2 viewer2.pc2 "$f2" $((f2 + 24)); then
  fail "the viewers' frames $f2-$((f2 + 24)) differ"
else
  echo "ok: tcpserversink viewers start at frames $f1 and $f2"
fi

# The example: segment files over HTTP, played by souphttpsrc.
if gst-inspect-1.0 souphttpsrc >/dev/null 2>&1; then
  if PORT=$((port + 1)) VIDEOSINK=fakesink timeout 120 \
      "$src/examples/serve_segments.sh" "$work/http" >out.txt 2>&1; then
    echo "ok: examples/serve_segments.sh"
  else
    fail "examples/serve_segments.sh"
  fi
else
  echo "skip: examples/serve_segments.sh (no souphttpsrc)"
fi
exit $status
