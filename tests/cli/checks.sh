#!/bin/bash
# Wrong output never exits 0, and errors say what is wrong: a non-finite
# position names its frame, vertex and value; compare refuses NaN/Inf and
# undefined metrics; --topology must give triangles; the setting bounds are
# meshwave.h's and a bad value names its option; MDD times that give no
# sensible rate fall back to 25 fps with a warning.
. "$(dirname "$0")/common.sh"

python3 - "$T" <<'PY'
import struct, sys
t = sys.argv[1]
def pc2(name, frames):
    with open(t + '/' + name, 'wb') as f:
        f.write(b'POINTCACHE2\0' + struct.pack('<iiffi', 1, len(frames[0]), 0, 1, len(frames)))
        for fr in frames:
            f.write(b''.join(struct.pack('<fff', *v) for v in fr))
def mdd(name, times, frames):
    with open(t + '/' + name, 'wb') as f:
        f.write(struct.pack('>ii', len(frames), len(frames[0])))
        f.write(b''.join(struct.pack('>f', x) for x in times))
        for fr in frames:
            f.write(b''.join(struct.pack('>fff', *v) for v in fr))
quad = lambda k: [(0, 0, 0.1 * k), (1, 0, 0), (0, 1, 0), (1, 1, 0.05 * k)]
moving = [quad(k) for k in range(6)]
pc2('quad.pc2', moving)
with open(t + '/quad.obj', 'w') as f:
    f.write('v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n')
with open(t + '/points.obj', 'w') as f:
    f.write('v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n')
nan, inf = float('nan'), float('inf')
pc2('nan.pc2', moving[:3] + [[(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, nan, 0)]] + moving[4:])
pc2('inf.pc2', moving[:2] + [[(0, 0, 0), (1, 0, -inf), (0, 1, 0), (1, 1, 0)]] + moving[3:])
# One vertex: KG's denominator (spread about the centroid) is 0.
pc2('one_a.pc2', [[(0, 0, 0)], [(1, 0, 0)], [(2, 1, 0)]])
pc2('one_b.pc2', [[(0, 0, 0.5)], [(1, 0, 0)], [(2, 1, 0)]])
# A reference that never moves from one point: every ratio's denominator is 0.
pc2('still_a.pc2', [[(1, 1, 1)] * 4] * 3)
pc2('still_b.pc2', [[(1, 1, 1)] * 3 + [(1, 1, 2)]] + [[(1, 1, 1)] * 4] * 2)
mdd('tiny.mdd', [k * 1e-30 for k in range(6)], moving)
mdd('thirty.mdd', [k / 30 for k in range(6)], moving)
# Beyond what the encoder codes: huge finite values, and a box under 1e-12.
pc2('huge.pc2', [[(x * 1.7e38 * (-1) ** (k + i), y, z) for i, (x, y, z) in enumerate(q)] for k, q in enumerate(moving)])
pc2('tiny.pc2', [[(x * 1e-40, y * 1e-40, z * 1e-40) for x, y, z in q] for q in moving])
PY
cp "$T/quad.obj" "$T/huge.obj"
cp "$T/quad.obj" "$T/tiny.obj"
cp "$T/quad.obj" "$T/thirty.obj"

# ---- non-finite positions ----
run 1 "$MW" encode "$T/nan.pc2" -o "$T/x.mwv"
err_has "frame 3, vertex 3: y = nan"
err_one_line
run 1 "$MW" convert "$T/inf.pc2" -o "$T/x.mdd"
err_has "frame 2, vertex 1: z = -inf"
for pair in "nan.pc2 quad.pc2" "quad.pc2 nan.pc2" "nan.pc2 nan.pc2" "inf.pc2 quad.pc2"; do
    set -- $pair
    run 1 "$MW" compare "$T/$1" "$T/$2"
    err_has "is not a finite position"
    run 1 "$MW" compare "$T/$1" "$T/$2" --json
    [ ! -s "$T/out" ] || fail "compare $1 $2 --json printed metrics: $(cat "$T/out")"
done

# ---- positions the encoder cannot code: an error, and the old output stays ----
echo OLD > "$T/keep.mwv"
run 1 "$MW" encode "$T/huge.pc2" -o "$T/keep.mwv"
err_has "frame 0, vertex 1: x = -1.7e+38 is beyond the +-1e+30 that meshwave codes"
err_one_line
run 1 "$MW" encode "$T/tiny.pc2" --topology "$T/quad.obj" -o "$T/keep.mwv"
err_has "is under 1e-12 across"
[ "$(cat "$T/keep.mwv")" = OLD ] || fail "a refused encode touched the old output"

# ---- undefined metrics ----
run 1 "$MW" compare "$T/one_a.pc2" "$T/one_b.pc2"
out_has "kg          undefined"
out_has "rmse/diag   0.129099"
err_has "kg is undefined"
grep -q inf "$T/out" && fail "compare printed inf: $(cat "$T/out")"
run 1 "$MW" compare "$T/one_a.pc2" "$T/one_b.pc2" --json
cp "$T/out" "$T/one.json"
check "$T/one.json" "j['kg'] is None and j['undefined'] == ['kg'] and j['rmse_diag'] > 0" \
    "single vertex: kg must be null and named undefined"
run 1 "$MW" compare "$T/still_a.pc2" "$T/still_b.pc2" --json
cp "$T/out" "$T/still.json"
check "$T/still.json" "j['undefined'] == ['kg', 'rmse_diag', 'max_diag']" \
    "a still point: every ratio is undefined"
# 0/0 is no error at all: identical inputs give 0 and exit 0.
run 0 "$MW" compare "$T/one_a.pc2" "$T/one_a.pc2" --json
cp "$T/out" "$T/same.json"
check "$T/same.json" "j['kg'] == 0 and j['rmse_diag'] == 0 and j['undefined'] == []" \
    "identical single vertex"
run 0 "$MW" compare "$T/quad.pc2" "$T/quad.pc2"
out_has "kg          0 %"

# ---- --topology must give triangles ----
run 1 "$MW" compare "$T/quad.pc2" "$T/quad.pc2" --topology "$T/quad.pc2"
err_has "--topology"
run 1 "$MW" encode "$T/quad.pc2" --topology "$T/quad.pc2" -o "$T/x.mwv"
err_has "--topology"
run 1 "$MW" encode "$T/quad.pc2" --topology "$T/points.obj" -o "$T/x.mwv"
err_has "no triangles"
run 1 "$MW" convert "$T/quad.pc2" --topology "$T/points.obj" -o "$T/x.mdd"
err_has "no triangles"
run 0 "$MW" encode "$T/quad.pc2" --topology "$T/quad.obj" -o "$T/x.mwv"
run 0 "$MW" info "$T/x.mwv" --json
cp "$T/out" "$T/x.json"
check "$T/x.json" "j['triangles'] == 2" "--topology quad.obj"

# ---- setting bounds: meshwave.h's, named by option ----
run 2 "$MW" encode "$T/quad.pc2" --rmse 1 -o "$T/x.mwv"
err_has "--rmse"
err_has "out of range"
err_one_line
run 0 "$MW" encode "$T/quad.pc2" --rmse 0.999 -o "$T/x.mwv"
run 2 "$MW" encode "$T/quad.pc2" --segment 4294967295 -o "$T/x.mwv"
err_has "--segment"
err_has "out of range [0, 65539]"
run 2 "$MW" encode "$T/quad.pc2" --segment 65540 -o "$T/x.mwv"
err_has "--segment"
run 0 "$MW" encode "$T/quad.pc2" --segment 65539 -o "$T/x.mwv"
run 2 "$MW" encode "$T/quad.pc2" --keep 1.5 -o "$T/x.mwv"
err_has "--keep"

# ---- MDD frame times ----
run 0 "$MW" encode "$T/tiny.mdd" -o "$T/tiny.mwv"
err_has "warning"
err_has "25 fps"
run 0 "$MW" info "$T/tiny.mwv" --json
cp "$T/out" "$T/tiny.json"
check "$T/tiny.json" "j['fps'] == 25" "times 1e-30 s apart: 25 fps"
run 0 "$MW" encode "$T/thirty.mdd" -o "$T/thirty.mwv"
[ ! -s "$T/err" ] || fail "an MDD at 30 fps warned: $(cat "$T/err")"
run 0 "$MW" info "$T/thirty.mwv" --json
cp "$T/out" "$T/thirty.json"
check "$T/thirty.json" "j['fps'] == 30" "an MDD at 30 fps"
echo "checks: ok"
