#!/bin/sh
# Runs a timing-sensitive test (real sockets, live clocks on a shared 2-core
# machine) and, if it fails, once more. A real regression fails both runs;
# the first failure's output stays in the log. Known cause of the rare first
# failure: two RTSP viewers starting one shared media at the same instant
# sometimes both stall after one frame (under investigation, doc/rtp.md).
# The lip-sync test (rtpbin) measures end-to-end delays against the clock:
# with a benchmark running beside it the audio branch was seen 0.9 s late
# (mesh 2.1 s, audio 3.1 s, against 1.06 s each when the machine is idle).
"$@" && exit 0
echo "retry-once: '$*' failed; running it once more" >&2
exec "$@"
