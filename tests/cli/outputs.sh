#!/bin/bash
# No command loses a user's file: every output (the .mwv, the .pc2/.mdd,
# NAME.obj beside it, each OBJ of a sequence, a single .obj) replaces the old
# file only when the whole command succeeded. On a failure before writing, or
# midway, every old file stays whole byte for byte and no temporary is left.
# An output that is the input under another name is refused.
. "$(dirname "$0")/common.sh"

# grid: 10 x 10 vertices, 162 triangles, 20 frames; late_nan: 40 frames with
# a NaN at frame 30, vertex 7.
python3 - "$T" <<'PY'
import math, struct, sys
t, N = sys.argv[1], 10
def gv(k):
    return [(i / (N - 1), j / (N - 1), 0.1 * math.sin(6.28 * (i / (N - 1) + k / 20)))
            for j in range(N) for i in range(N)]
tris = [(j*N+i, j*N+i+1, j*N+i+N) for j in range(N-1) for i in range(N-1)] + \
       [(j*N+i+1, j*N+i+N+1, j*N+i+N) for j in range(N-1) for i in range(N-1)]
def obj(path):
    with open(path, 'w') as f:
        f.write(''.join('v %r %r %r\n' % v for v in gv(0)))
        f.write(''.join('f %d %d %d\n' % (a + 1, b + 1, c + 1) for a, b, c in tris))
def pc2(path, nf, fn):
    with open(path, 'wb') as f:
        f.write(b'POINTCACHE2\0' + struct.pack('<iiffi', 1, N * N, 0, 1, nf))
        for k in range(nf):
            f.write(b''.join(struct.pack('<fff', *v) for v in fn(k)))
nan = float('nan')
pc2(t + '/grid.pc2', 20, gv)
obj(t + '/grid.obj')
pc2(t + '/late_nan.pc2', 40,
    lambda k: [(nan,) * 3 if (k == 30 and i == 7) else v for i, v in enumerate(gv(k))])
obj(t + '/late_nan.obj')
PY

# plant FILE...: gives each file old contents; intact FILE...: they still
# hold them; fresh FILE...: they were replaced.
plant() {
    local f
    for f in "$@"; do
        mkdir -p "$(dirname "$f")"
        printf 'OLD %s\n' "$(basename "$f")" >"$f"
    done
}
intact() {
    local f
    for f in "$@"; do
        [ -f "$f" ] || fail "$f is gone"
        [ "$(cat "$f")" = "OLD $(basename "$f")" ] || fail "$f was overwritten"
    done
}
fresh() {
    local f
    for f in "$@"; do
        [ -f "$f" ] || fail "$f is missing"
        [ "$(head -c 4 "$f")" != "OLD " ] || fail "$f still holds the old contents"
    done
}
no_temps() {
    local left
    left=$(find "$T" -name '.meshwave-*')
    [ -z "$left" ] || fail "temporaries left behind: $left"
}

# A stream of 5 segments (11 records), and the same with a corrupt record
# after three segments: decode with wait writes 12 frames, then fails.
run 0 "$MW" encode "$T/grid.pc2" --segment 4 -o "$T/g.mwv"
python3 - "$T/g.mwv" "$T/bad.mwv" <<'PY'
import struct, sys
d = bytearray(open(sys.argv[1], 'rb').read())
starts, pos = [], 0
while pos < len(d):
    n = struct.unpack('<I', d[pos + 2:pos + 6])[0]
    starts.append((pos, n))
    pos += n + 10
assert len(starts) == 11, 'expected 11 records, got %d' % len(starts)
pos, n = starts[8]
d[pos + 6 + n // 2] ^= 0x55
open(sys.argv[2], 'wb').write(d)
PY

# ---- encode ----
plant "$T/o.mwv"
run 1 "$MW" encode "$T/nope.pc2" -o "$T/o.mwv"
intact "$T/o.mwv"
# Fails at frame 30, after the first segments' packets were written.
run 1 "$MW" encode "$T/late_nan.pc2" --segment 4 -o "$T/o.mwv"
err_has "frame 30"
intact "$T/o.mwv"
no_temps
run 0 "$MW" encode "$T/grid.pc2" -o "$T/o.mwv"
fresh "$T/o.mwv"
run 0 "$MW" info "$T/o.mwv"
# The mode a new file gets, not mkstemp's 0600.
rm -f "$T/m.mwv"
(umask 027; "$MW" encode "$T/grid.pc2" -o "$T/m.mwv") || fail "encode with umask 027"
[ "$(stat -c %a "$T/m.mwv")" = 640 ] || fail "mode $(stat -c %a "$T/m.mwv") under umask 027"
"$MW" encode "$T/grid.pc2" -o - >"$T/stdout.mwv" || fail "encode -o -"
cmp -s "$T/stdout.mwv" "$T/o.mwv" || fail "encode -o - differs from the file"

# ---- decode to a point cache with NAME.obj beside it ----
plant "$T/old.pc2" "$T/old.obj" "$T/old.mdd"
run 1 "$MW" decode "$T/g.mwv" --truncate 300 -o "$T/old.pc2"
intact "$T/old.pc2" "$T/old.obj"
run 1 "$MW" decode "$T/bad.mwv" -o "$T/old.pc2"
err_has "corrupt record"
intact "$T/old.pc2" "$T/old.obj"
run 1 "$MW" decode "$T/bad.mwv" -o "$T/old.mdd"
intact "$T/old.mdd" "$T/old.obj"
no_temps
run 0 "$MW" decode "$T/g.mwv" -o "$T/old.pc2"
fresh "$T/old.pc2" "$T/old.obj"
[ "$(pc2_frames "$T/old.pc2")" = 20 ] || fail "decode: $(pc2_frames "$T/old.pc2") frames"
[ "$(obj_count "$T/old.obj" f)" = 162 ] || fail "decode: NAME.obj has no faces"
"$MW" decode "$T/g.mwv" -o - >"$T/stdout.pc2" || fail "decode -o -"
cmp -s "$T/stdout.pc2" "$T/old.pc2" || fail "decode -o - differs from the file"

# A target the rename cannot replace (a directory): the error names it, and
# NAME.obj, which would follow, stays old.
mkdir -p "$T/dir.pc2"
plant "$T/dir.obj"
run 1 "$MW" decode "$T/g.mwv" -o "$T/dir.pc2"
err_has "dir.pc2"
intact "$T/dir.obj"
no_temps

# ---- decode to an OBJ sequence and to one OBJ ----
plant "$T/seq/0000.obj" "$T/seq/0005.obj" "$T/seq/0019.obj"
run 1 "$MW" decode "$T/bad.mwv" -o "$T/seq/%04d.obj"
intact "$T/seq/0000.obj" "$T/seq/0005.obj" "$T/seq/0019.obj"
[ ! -e "$T/seq/0001.obj" ] || fail "a failed decode left sequence files"
no_temps
run 0 "$MW" decode "$T/g.mwv" -o "$T/seq/%04d.obj"
fresh "$T/seq/0000.obj" "$T/seq/0005.obj" "$T/seq/0019.obj"
[ "$(ls "$T/seq" | wc -l)" = 20 ] || fail "decode: $(ls "$T/seq" | wc -l) sequence files"
plant "$T/one.obj"
run 1 "$MW" decode "$T/g.mwv" --truncate 300 -o "$T/one.obj"
intact "$T/one.obj"
run 0 "$MW" decode "$T/g.mwv" -o "$T/one.obj"
fresh "$T/one.obj"

# ---- convert ----
plant "$T/c.mdd" "$T/c.obj"
# late_nan.obj beside the input gives triangles, so c.obj would be written.
run 1 "$MW" convert "$T/late_nan.pc2" -o "$T/c.mdd"
err_has "frame 30, vertex 7"
intact "$T/c.mdd" "$T/c.obj"
no_temps
run 0 "$MW" convert "$T/grid.pc2" -o "$T/c.mdd"
fresh "$T/c.mdd" "$T/c.obj"

# The output is the input under another name: refused, the input untouched.
cp "$T/grid.pc2" "$T/a.pc2"
cp "$T/grid.pc2" "$T/keep.pc2"
run 2 "$MW" convert "$T/a.pc2" -o "$T/./a.pc2"
err_has "is the input"
cmp -s "$T/a.pc2" "$T/keep.pc2" || fail "convert a.pc2 -o ./a.pc2 changed its input"
(cd "$T" && "$MW" convert a.pc2 -o ./a.pc2 2>/dev/null) && fail "convert a.pc2 -o ./a.pc2 succeeded"
cmp -s "$T/a.pc2" "$T/keep.pc2" || fail "convert a.pc2 -o ./a.pc2 changed its input"
ln -sf a.pc2 "$T/link.pc2"
run 2 "$MW" convert "$T/a.pc2" -o "$T/link.pc2"
err_has "is the input"
cmp -s "$T/a.pc2" "$T/keep.pc2" || fail "convert through a symbolic link changed its input"
# A link to another file: the link becomes the new file, its target stays.
plant "$T/other.pc2"
ln -sf other.pc2 "$T/tolink.pc2"
run 0 "$MW" convert "$T/a.pc2" -o "$T/tolink.pc2"
intact "$T/other.pc2"
[ ! -L "$T/tolink.pc2" ] && [ "$(pc2_frames "$T/tolink.pc2")" = 20 ] ||
    fail "convert to a symbolic link did not replace the link"
ln -f "$T/a.pc2" "$T/hard.pc2"
run 2 "$MW" convert "$T/hard.pc2" -o "$T/a.pc2"
cmp -s "$T/a.pc2" "$T/keep.pc2" || fail "convert through a hard link changed its input"
run 2 "$MW" encode "$T/g.mwv" -o "$T/./g.mwv"
err_has "is the input"
# convert a.obj -o a.pc2: a.obj beside the output is the input: left alone.
"$MW" decode "$T/g.mwv" -o "$T/s.obj" 2>/dev/null || fail "decode to s.obj"
cp "$T/s.obj" "$T/s.keep"
run 0 "$MW" convert "$T/s.obj" -o "$T/s.pc2"
cmp -s "$T/s.obj" "$T/s.keep" || fail "convert s.obj -o s.pc2 rewrote s.obj"

# ---- simulate ----
plant "$T/sim.pc2" "$T/sim.obj"
run 2 "$MW" simulate cloth --frames 0 -o "$T/sim.pc2"
intact "$T/sim.pc2" "$T/sim.obj"
run 0 "$MW" simulate cloth --frames 5 -o "$T/sim.pc2"
fresh "$T/sim.pc2" "$T/sim.obj"
[ "$(pc2_frames "$T/sim.pc2")" = 5 ] || fail "simulate: $(pc2_frames "$T/sim.pc2") frames"
no_temps
echo "outputs: ok"
