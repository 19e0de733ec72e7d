#!/bin/bash
# Usage errors exit 2 with one line and a hint; --help and --version exit 0.
. "$(dirname "$0")/common.sh"

usage_error() {
    run 2 "$MW" "$@"
    err_one_line
    err_has "--help"
}

usage_error
usage_error frobnicate
usage_error --frobnicate
usage_error encode
usage_error encode "$T/in.pc2"
usage_error encode "$T/in.pc2" -o
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --frobnicate
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --rmse 1e-4 --bpfv 2
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --rmse abc
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --rmse 1e-4x
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --rmse -1
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --bpfv ''
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --fps 0
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --fps 25/0
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --segment 1.5
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --segment -3
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --keep 2
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --profile fancy
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --prefilter jerk
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --order random
usage_error encode "$T/in.pc2" -o "$T/out.pc2"
usage_error encode "$T/in.pc2" "$T/other.pc2" -o "$T/out.mwv"
usage_error decode "$T/in.mwv"
usage_error decode "$T/in.mwv" -o "$T/out.pc2" --truncate 12k
usage_error decode "$T/in.mwv" -o "$T/out.pc2" --truncate -1
usage_error decode "$T/in.mwv" -o "$T/out.pc2" --strategy later
usage_error decode "$T/in.mwv" -o "$T/out.pc2" --threads 65
usage_error encode "$T/in.pc2" -o "$T/out.mwv" --threads -1
usage_error decode "$T/in.mwv" -o "$T/out.mwv"
usage_error decode "$T/in.mwv" -o "$T/out.xyz"
usage_error decode "$T/in.mwv" -o "$T/out-%d-%d.obj"
usage_error info
usage_error info "$T/in.mwv" --frobnicate
usage_error compare "$T/a.pc2"
usage_error compare "$T/a.pc2" "$T/b.pc2" "$T/c.pc2"
usage_error convert "$T/a.pc2"
usage_error convert "$T/a.pc2" -o "$T/b.mwv"
usage_error simulate
usage_error simulate lava -o "$T/x.pc2"
usage_error simulate cloth
usage_error simulate cloth -o "$T/x.pc2" --frames 12x
usage_error simulate cloth -o "$T/x.pc2" --frames 0
usage_error simulate cloth -o "$T/x.pc2" --resolution ten
usage_error simulate cloth -o "$T/x.pc2" --frames=

# Nothing was created by a usage error.
[ -z "$(ls -A "$T" | grep -v '^out$\|^err$' || true)" ] || fail "usage errors created files: $(ls "$T")"

run 0 "$MW" --help
for line in "meshwave encode INPUT -o OUT.mwv" "meshwave decode IN.mwv -o OUTPUT" \
            "meshwave info IN.mwv" "meshwave compare REFERENCE TEST" \
            "meshwave convert INPUT -o OUTPUT" "meshwave simulate cloth -o OUT.pc2"; do
    out_has "$line"
done
[ ! -s "$T/err" ] || fail "--help wrote to stderr"

for cmd in encode decode info compare convert simulate; do
    run 0 "$MW" $cmd --help
    out_has "usage: meshwave $cmd"
    run 0 "$MW" $cmd -h
    out_has "usage: meshwave $cmd"
done
run 0 "$MW" help decode
out_has "usage: meshwave decode IN.mwv -o OUTPUT [--truncate BYTES] [--strategy wait|play]"
run 0 "$MW" encode --help
out_has "[--rmse R | --bpfv B]"
out_has "[--order time|depth-first|progressive] [--segment FRAMES]"
run 0 "$MW" info --help
out_has "[--schedule] [--json]"

run 0 "$MW" --version
grep -Eq '^meshwave [0-9]+\.[0-9]+\.[0-9]+ \(stream format [0-9]+\)$' "$T/out" ||
    fail "--version prints '$(cat "$T/out")'"
echo ok
