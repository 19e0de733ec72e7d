#!/bin/sh
# The whole test suite: a normal build with every test, then a build with
# AddressSanitizer and UndefinedBehaviorSanitizer that runs them again, the
# plugin's included. Build trees: build/ and build-asan/. On the 2-core
# machine the sanitizer half's tests take about 12 minutes, 3 of them the gst
# suite.
set -eu
cd "$(dirname "$0")/.."

status=0
[ -f build/build.ninja ] || meson setup build
ninja -C build
meson test -C build --print-errorlogs --num-processes 2 || status=1

# The plugin is built and its gst-check tests run here too (tests/meson.build
# preloads the sanitizer runtimes for GStreamer's own programs and points
# the sanitizers at tests/lsan.supp and tests/ubsan.supp). Not here: the
# renderer (OSMesa), and the rtp suite, whose live, timed tests are run by
# the normal build.
asan_opts="-Db_sanitize=address,undefined -Db_lundef=false -Dbuildtype=debug -Dplugin=auto -Drenderer=disabled"
if [ -f build-asan/build.ninja ]; then
  meson configure build-asan $asan_opts
else
  meson setup build-asan $asan_opts
fi
ninja -C build-asan
# The sanitizers make every test about three times slower: so are the
# timeouts (each is a bound only a hang should reach).
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    meson test -C build-asan --print-errorlogs --num-processes 2 --no-suite rtp \
    --timeout-multiplier 3 || status=1

# One closing line that any CI reader understands.
python3 - build/meson-logs/testlog.json build-asan/meson-logs/testlog.json <<'PY'
import json, sys
passed = failed = skipped = 0
for path in sys.argv[1:]:
    for line in open(path):
        r = json.loads(line)["result"]
        if r in ("OK", "EXPECTEDFAIL"): passed += 1
        elif r == "SKIP": skipped += 1
        else: failed += 1
print(f"{passed} passed, {failed} failed, {skipped} skipped")
PY
exit $status
