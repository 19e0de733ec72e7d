#!/bin/bash
# decode --truncate: wait keeps the complete frames, play gives them all.
. "$(dirname "$0")/common.sh"

run 0 "$MW" simulate cloth -o "$T/cloth.pc2" --frames 200
read -r V F < <(pc2_counts "$T/cloth.pc2")
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/cloth.mwv"
SIZE=$(filesize "$T/cloth.mwv")
HALF=$(( SIZE / 2 ))

run 0 "$MW" decode "$T/cloth.mwv" -o "$T/full.pc2"
FULL=$(pc2_frames "$T/full.pc2")
[ "$FULL" = "$F" ] || fail "full decode: $FULL frames of $F"

run 0 "$MW" decode "$T/cloth.mwv" -o "$T/wait.pc2" --truncate $HALF
WAIT=$(pc2_frames "$T/wait.pc2")
[ "$WAIT" -lt "$FULL" ] || fail "wait at half the file: $WAIT frames, not fewer than $FULL"
[ "$WAIT" -ge 1 ] || fail "wait at half the file: no frames"
[ "$(filesize "$T/wait.pc2")" = $(( 32 + WAIT * V * 12 )) ] || fail "wait.pc2 size does not match its header"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/wait-explicit.pc2" --truncate $HALF --strategy wait
cmp -s "$T/wait.pc2" "$T/wait-explicit.pc2" || fail "wait is not the default"

# The frames wait gives are final: the same as the full decode's.
python3 - "$T/wait.pc2" "$T/full.pc2" "$WAIT" "$V" <<'PY' || fail "wait frames differ from the full decode"
import sys
a = open(sys.argv[1], 'rb').read()
b = open(sys.argv[2], 'rb').read()
n = int(sys.argv[3]) * int(sys.argv[4]) * 12
sys.exit(0 if a[32:32 + n] == b[32:32 + n] else 1)
PY

# The schedule predicts what wait gives.
run 0 "$MW" info "$T/cloth.mwv" --json --schedule
cp "$T/out" "$T/s.json"
check "$T/s.json" "max([s['complete'] for s in j['schedule'] if s['end'] <= $HALF] + [0]) == $WAIT" "schedule and truncated decode disagree"

run 0 "$MW" decode "$T/cloth.mwv" -o "$T/play.pc2" --truncate $HALF --strategy play
[ "$(pc2_frames "$T/play.pc2")" = "$F" ] || fail "play at half the file: $(pc2_frames "$T/play.pc2") frames, not $F"
run 0 "$MW" compare "$T/cloth.pc2" "$T/play.pc2" --json
cp "$T/out" "$T/p.json"
check "$T/p.json" "j['rmse_diag'] == j['rmse_diag'] and j['frames'] == $F" "play output"

# Other cut points: MDD and the OBJ sequence follow the same rules.
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/wait.mdd" --truncate $HALF
run 0 "$MW" compare "$T/wait.pc2" "$T/wait.mdd" --json
cp "$T/out" "$T/m.json"
check "$T/m.json" "j['frames'] == $WAIT and j['rmse_diag'] == 0" "wait to mdd"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/beyond.pc2" --truncate $(( SIZE * 2 ))
cmp -s "$T/beyond.pc2" "$T/full.pc2" || fail "--truncate past the end is not the full decode"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/exact.pc2" --truncate $SIZE
cmp -s "$T/exact.pc2" "$T/full.pc2" || fail "--truncate at the size is not the full decode"
run 1 "$MW" decode "$T/cloth.mwv" -o "$T/none.pc2" --truncate 0
err_has "cloth.mwv"
run 1 "$MW" decode "$T/cloth.mwv" -o "$T/none.pc2" --truncate 5
err_has "cloth.mwv"

# Every tenth of the file: wait never shrinks as more arrives.
prev=0
for k in 3 4 5 6 7 8 9; do
    run 0 "$MW" decode "$T/cloth.mwv" -o "$T/k.pc2" --truncate $(( SIZE * k / 10 ))
    n=$(pc2_frames "$T/k.pc2")
    [ "$n" -ge "$prev" ] || fail "wait at $k/10 gives $n frames, fewer than $prev before"
    prev=$n
done

# Threads change nothing: the same files from whole and truncated streams,
# waiting and playing, and the same stream from the encoder (in segments).
for t in 2 0; do
    run 0 "$MW" decode "$T/cloth.mwv" -o "$T/full-t$t.pc2" --threads $t
    cmp -s "$T/full-t$t.pc2" "$T/full.pc2" || fail "--threads $t: the full decode differs"
    run 0 "$MW" decode "$T/cloth.mwv" -o "$T/wait-t$t.pc2" --truncate $HALF --threads $t
    cmp -s "$T/wait-t$t.pc2" "$T/wait.pc2" || fail "--threads $t: the truncated wait decode differs"
    run 0 "$MW" decode "$T/cloth.mwv" -o "$T/play-t$t.pc2" --truncate $HALF --strategy play --threads $t
    cmp -s "$T/play-t$t.pc2" "$T/play.pc2" || fail "--threads $t: the truncated play decode differs"
done
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/seg.mwv" --segment 40
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/seg-t2.mwv" --segment 40 --threads 2
cmp -s "$T/seg.mwv" "$T/seg-t2.mwv" || fail "encode --threads 2: another stream"
echo ok
