#!/bin/bash
# info describes the stream consistently with its input; the schedule only moves forward.
. "$(dirname "$0")/common.sh"

run 0 "$MW" simulate cloth -o "$T/cloth.pc2" --frames 120
read -r V F < <(pc2_counts "$T/cloth.pc2")
TRI=$(obj_count "$T/cloth.obj" f)
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/cloth.mwv" --fps 30
SIZE=$(filesize "$T/cloth.mwv")

run 0 "$MW" info "$T/cloth.mwv" --json
cp "$T/out" "$T/i.json"
check "$T/i.json" "all(k in j for k in ('bytes', 'vertices', 'triangles', 'frames', 'bpfv', 'packets'))" "fields missing"
check "$T/i.json" "j['vertices'] == $V and j['frames'] == $F and j['triangles'] == $TRI" "counts"
check "$T/i.json" "j['bytes'] == $SIZE" "bytes is not the file size"
check "$T/i.json" "abs(j['bpfv'] - 8.0 * $SIZE / ($V * $F)) < 1e-6 * j['bpfv']" "bpfv is not 8 * bytes / (V * F)"
check "$T/i.json" "j['fps'] == 30" "fps"
check "$T/i.json" "j['packets']['header'] == 1 and j['packets']['end'] == 1" "one header, one end"
check "$T/i.json" "j['packets']['total'] == sum(v for k, v in j['packets'].items() if k != 'total')" "packet total"
check "$T/i.json" "j['profile'] == 'default' and j['order'] == 'time'" "defaults"
check "$T/i.json" "'schedule' not in j" "schedule without --schedule"
# Segments tile the frames in order (the encoder may cut the drape where it settles).
check "$T/i.json" "j['segments'][0]['start'] == 0 and all(a['start'] + a['frames'] == b['start'] and a['index'] + 1 == b['index'] for a, b in zip(j['segments'], j['segments'][1:]))" "segments do not follow one another"
check "$T/i.json" "sum(g['frames'] for g in j['segments']) == $F" "segments do not cover the frames"
check "$T/i.json" "len(j['segments']) == j['packets']['key'] + 1" "one KEY per segment after the first"

run 0 "$MW" info "$T/cloth.mwv" --json --schedule
cp "$T/out" "$T/s.json"
check "$T/s.json" "len(j['schedule']) == j['packets']['total']" "one schedule entry per record"
check "$T/s.json" "all(a['complete'] <= b['complete'] for a, b in zip(j['schedule'], j['schedule'][1:]))" "complete decreases"
check "$T/s.json" "all(a['end'] < b['end'] for a, b in zip(j['schedule'], j['schedule'][1:]))" "ends do not increase"
check "$T/s.json" "j['schedule'][-1]['complete'] == j['frames'] == $F" "the schedule does not end at frames"
check "$T/s.json" "j['schedule'][-1]['end'] == j['bytes']" "the last record does not end the file"
check "$T/s.json" "j['schedule'][0]['complete'] < $F" "every frame complete after the header"

# The text forms.
run 0 "$MW" info "$T/cloth.mwv"
for key in vertices triangles frames fps profile prefilter order segment segments bytes bpfv packets; do
    grep -q "^$key " "$T/out" || fail "info does not print $key"
done
grep -q "^vertices *$V\$" "$T/out" || fail "info text: vertices"
grep -q "^frames *$F\$" "$T/out" || fail "info text: frames"
run 0 "$MW" info "$T/cloth.mwv" --schedule
out_has "complete"
[ "$(tail -n 1 "$T/out" | awk '{print $3}')" = "$F" ] || fail "the schedule table does not end at $F"

# From stdin.
run 0 "$MW" info - --json <"$T/cloth.mwv"
cp "$T/out" "$T/stdin.json"
check "$T/stdin.json" "j['bytes'] == $SIZE and j['frames'] == $F" "info from stdin"
echo ok
