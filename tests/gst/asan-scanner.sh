#!/bin/sh
# gst-plugin-scanner for a sanitizer build (tests/meson.build sets
# GST_PLUGIN_SCANNER to this). The scanner is GStreamer's program and loads
# every plugin on the system to register it; their one-off allocations at
# load time are not ours, so it runs without leak checking. Our plugin's
# init still runs, leak-checked, in each test process that uses it.
# MW_GST_PLUGIN_SCANNER is the real scanner.
ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" exec "$MW_GST_PLUGIN_SCANNER" "$@"
