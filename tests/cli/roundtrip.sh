#!/bin/bash
# encode / decode of the cloth meets the default quality target.
. "$(dirname "$0")/common.sh"

run 0 "$MW" simulate cloth -o "$T/cloth.pc2"
read -r V F < <(pc2_counts "$T/cloth.pc2")
TRI=$(obj_count "$T/cloth.obj" f)

run 0 "$MW" encode "$T/cloth.pc2" -o "$T/cloth.mwv"
[ ! -s "$T/err" ] || fail "encode printed to a non-terminal stderr without -v: $(cat "$T/err")"
[ ! -s "$T/out" ] || fail "encode printed to stdout"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/dec.pc2"
[ "$(pc2_counts "$T/dec.pc2")" = "$V $F" ] || fail "decoded counts $(pc2_counts "$T/dec.pc2"), expected $V $F"
[ "$(obj_count "$T/dec.obj" f)" = "$TRI" ] || fail "decode did not write the topology beside the PC2"
[ "$(obj_count "$T/dec.obj" v)" = "$V" ] || fail "dec.obj has the wrong vertex count"

run 0 "$MW" compare "$T/cloth.pc2" "$T/dec.pc2" --json
cp "$T/out" "$T/q.json"
check "$T/q.json" "j['vertices'] == $V and j['frames'] == $F" "compare counts"
check "$T/q.json" "j['rmse_diag'] <= 1e-4" "rmse/diag above 1e-4"
check "$T/q.json" "j['max_diag'] < 2e-3" "max/diag not below 2e-3"
check "$T/q.json" "j['kg'] >= 0" "kg"

# Comparing against the stream directly decodes it on the fly, same numbers.
run 0 "$MW" compare "$T/cloth.pc2" "$T/cloth.mwv" --json
cp "$T/out" "$T/q2.json"
check "$T/q2.json" "j['rmse_diag'] == $(json "$T/q.json" "repr(j['rmse_diag'])")" "on-the-fly compare differs"
run 0 "$MW" compare "$T/cloth.mwv" "$T/dec.pc2" --json
cp "$T/out" "$T/q3.json"
check "$T/q3.json" "j['rmse_diag'] == 0" "the decoded PC2 is not the stream's frames"
run 0 "$MW" compare "$T/cloth.pc2" "$T/dec.pc2"
out_has "rmse/diag"
out_has "max/diag"
out_has "kg"

# -v prints the summary line.
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/v.mwv" -v
err_has "bpfv"
err_has "bytes"
cmp -s "$T/cloth.mwv" "$T/v.mwv" || fail "two encodes of the same input differ"

# Other formats of the same output.
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/dec.mdd"
run 0 "$MW" compare "$T/dec.pc2" "$T/dec.mdd" --json
cp "$T/out" "$T/m.json"
check "$T/m.json" "j['rmse_diag'] == 0" "decode to mdd differs"
mkdir -p "$T/seq"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/seq/%03d.obj"
[ -f "$T/seq/000.obj" ] && [ -f "$T/seq/$(printf %03d $((F - 1))).obj" ] || fail "decode to an OBJ sequence"
run 0 "$MW" convert "$T/cloth.mwv" -o "$T/conv.pc2"
cmp -s "$T/conv.pc2" "$T/dec.pc2" || fail "convert from .mwv differs from decode"

# Settings that change the stream still decode to the right counts.
variant() {
    local name=$1 bound=$2
    shift 2
    run 0 "$MW" encode "$T/cloth.pc2" -o "$T/$name.mwv" "$@"
    run 0 "$MW" compare "$T/cloth.pc2" "$T/$name.mwv" --json
    cp "$T/out" "$T/$name.json"
    check "$T/$name.json" "j['vertices'] == $V and j['frames'] == $F" "$name: counts"
    check "$T/$name.json" "j['rmse_diag'] <= $bound" "$name: rmse/diag above $bound"
}
variant segments 1e-3 --segment 64
variant depth 1e-3 --order depth-first
variant progressive 1e-3 --order progressive
variant coarse 1e-2 --rmse 1e-3
variant rate 1 --bpfv 2
variant paper 1 --profile paper
variant paper-accel 1 --profile paper --prefilter acceleration --keep 0.2
variant fps 1e-3 --fps 30000/1001
variant levels 1e-3 --levels 5
run 0 "$MW" info "$T/levels.mwv" --json
cp "$T/out" "$T/levels-info.json"
check "$T/levels-info.json" "j['levels'] == 5 and j['format_version'] == 4" "--levels 5"
run 2 "$MW" encode "$T/cloth.pc2" -o "$T/bad.mwv" --levels 0
run 2 "$MW" encode "$T/cloth.pc2" -o "$T/bad.mwv" --levels 17
# Steps along time are the default: one step is bigger on the cloth, whose
# motion settles early, at the same target.
variant steps 5e-4 --rmse 5e-4
variant uniform 5e-4 --rmse 5e-4 --uniform-steps
[ "$(stat -c %s "$T/steps.mwv")" -lt "$(stat -c %s "$T/uniform.mwv")" ] ||
    fail "steps along time: $(stat -c %s "$T/steps.mwv") bytes, one step $(stat -c %s "$T/uniform.mwv")"
run 0 "$MW" info "$T/fps.mwv" --json
cp "$T/out" "$T/fps-info.json"
check "$T/fps-info.json" "(j['fps_num'], j['fps_den']) == (30000, 1001)" "--fps 30000/1001"
run 0 "$MW" info "$T/paper.mwv" --json
cp "$T/out" "$T/paper-info.json"
check "$T/paper-info.json" "j['profile'] == 'paper'" "--profile paper"
run 0 "$MW" info "$T/segments.mwv" --json
cp "$T/out" "$T/seg-info.json"
check "$T/seg-info.json" "j['segment_frames'] == 64" "--segment 64"

# An OBJ sequence encodes with its own triangles; --topology names them for a bare PC2.
run 0 "$MW" encode "$T/seq/%03d.obj" -o "$T/seq.mwv"
cp "$T/cloth.pc2" "$T/bare.pc2"
run 0 "$MW" encode "$T/bare.pc2" --topology "$T/cloth.obj" -o "$T/bare.mwv"
for s in seq bare; do
    run 0 "$MW" info "$T/$s.mwv" --json
    cp "$T/out" "$T/$s-info.json"
    check "$T/$s-info.json" "j['triangles'] == $TRI" "$s.mwv lost the triangles"
done
echo ok
