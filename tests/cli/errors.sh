#!/bin/bash
# Bad input exits 1 with one line naming the file.
. "$(dirname "$0")/common.sh"

bad_input() {
    local name=$1
    shift
    run 1 "$MW" "$@"
    err_has "$name"
}

bad_input nope.pc2 encode "$T/nope.pc2" -o "$T/x.mwv"
err_one_line
[ ! -e "$T/x.mwv" ] || fail "a failed encode left its output"
bad_input nope.mwv decode "$T/nope.mwv" -o "$T/x.pc2"
err_one_line
bad_input nope.mwv info "$T/nope.mwv"
bad_input nope.pc2 compare "$T/nope.pc2" "$T/nope2.pc2"
bad_input nope.mdd convert "$T/nope.mdd" -o "$T/x.pc2"
bad_input "$T/nodir" simulate cloth -o "$T/nodir/x.pc2" --frames 3

# Not a stream at all.
printf 'this is not a meshwave stream\n' >"$T/garbage.mwv"
bad_input garbage.mwv decode "$T/garbage.mwv" -o "$T/x.pc2"
err_one_line
bad_input garbage.mwv info "$T/garbage.mwv"
bad_input garbage.mwv decode "$T/garbage.mwv" -o "$T/x.pc2" --strategy play
: >"$T/empty.mwv"
bad_input empty.mwv decode "$T/empty.mwv" -o "$T/x.pc2"
bad_input stdin decode - -o "$T/x.pc2" <"$T/garbage.mwv"

# A PC2 cut short, and one whose header lies.
python3 - "$T" <<'PY'
import struct, sys
t = sys.argv[1]
head = lambda v, n: b'POINTCACHE2\0' + struct.pack('<iiffi', 1, v, 0.0, 1.0, n)
frames = b''.join(struct.pack('<3f', i, f, 0.5) for f in range(4) for i in range(3))
open(t + '/short.pc2', 'wb').write(head(3, 4) + frames[:-7])
open(t + '/ok.pc2', 'wb').write(head(3, 4) + frames)
open(t + '/liar.pc2', 'wb').write(head(-5, 4) + frames)
PY
bad_input short.pc2 convert "$T/short.pc2" -o "$T/short.mdd"
err_one_line
bad_input liar.pc2 convert "$T/liar.pc2" -o "$T/liar.mdd"
bad_input short.pc2 compare "$T/ok.pc2" "$T/short.pc2"
run 0 "$MW" compare "$T/ok.pc2" "$T/ok.pc2" --json

# A topology that does not fit.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n' >"$T/four.obj"
bad_input four.obj encode "$T/ok.pc2" --topology "$T/four.obj" -o "$T/x.mwv"
bad_input four.obj convert "$T/ok.pc2" --topology "$T/four.obj" -o "$T/x.mdd"

# A real stream with a flipped byte: wait fails naming the file, play goes on.
run 0 "$MW" simulate cloth -o "$T/cloth.pc2" --frames 40
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/cloth.mwv"
python3 - "$T/cloth.mwv" "$T/flipped.mwv" <<'PY'
import struct, sys
d = bytearray(open(sys.argv[1], 'rb').read())
# Frame the records ('MW', u32 length, payload, u32 CRC) and flip a payload
# byte of one in the middle, after the header.
starts, pos = [], 0
while pos < len(d):
    assert d[pos:pos + 2] == b'MW', 'not a record at %d' % pos
    n = struct.unpack('<I', d[pos + 2:pos + 6])[0]
    starts.append((pos, n))
    pos += n + 10
assert len(starts) >= 3, 'too few records to corrupt one in the middle'
pos, n = starts[len(starts) // 2]
d[pos + 6 + n // 2] ^= 0x55
open(sys.argv[2], 'wb').write(d)
PY
bad_input flipped.mwv decode "$T/flipped.mwv" -o "$T/flipped.pc2"
err_one_line
bad_input flipped.mwv info "$T/flipped.mwv"
run 0 "$MW" decode "$T/flipped.mwv" -o "$T/flipped.pc2" --strategy play
err_has "warning"
[ "$(pc2_frames "$T/flipped.pc2")" = 40 ] || fail "play over a corrupt record: $(pc2_frames "$T/flipped.pc2") frames"

# The same stream cut short (not by --truncate) is an error with wait.
head -c $(( $(filesize "$T/cloth.mwv") - 3 )) "$T/cloth.mwv" >"$T/cut.mwv"
bad_input cut.mwv decode "$T/cut.mwv" -o "$T/cut.pc2"

# Two streams cat'ed into one file (another mesh, another header): an error
# naming where the second starts, for decode and for info, not a crash or
# frames of the wrong size. The same stream twice is one stream repeated.
run 0 "$MW" simulate cloth -o "$T/other.pc2" --frames 10 --resolution 900
run 0 "$MW" encode "$T/other.pc2" -o "$T/other.mwv"
cat "$T/cloth.mwv" "$T/other.mwv" >"$T/two.mwv"
bad_input two.mwv decode "$T/two.mwv" -o "$T/two.pc2"
err_has "second stream starts at byte $(filesize "$T/cloth.mwv")"
bad_input two.mwv info --schedule "$T/two.mwv"
err_has "second stream"
cat "$T/cloth.mwv" "$T/cloth.mwv" >"$T/twice.mwv"
run 0 "$MW" info "$T/twice.mwv"
echo ok
