# The decoder's fuzz target: always built into a replay driver that runs the
# corpus and the past crashers; with -Dfuzzing=true (clang) also as a
# libFuzzer binary: build/tests/fuzz/fuzz_decoder tests/fuzz/corpus
replay = executable('fuzz_replay', 'fuzz_decoder.c', 'replay.c',
  dependencies : [meshwave_dep])
test('fuzz-replay', replay, args : [meson.current_source_dir() / 'corpus',
  meson.current_source_dir() / 'crashers'], suite : 'robustness', timeout : 300)

if get_option('fuzzing')
  if cc.get_id() != 'clang'
    error('-Dfuzzing=true needs clang: CC=clang meson setup ...')
  endif
  executable('fuzz_decoder', 'fuzz_decoder.c',
    c_args : ['-fsanitize=fuzzer'], link_args : ['-fsanitize=fuzzer'],
    dependencies : [meshwave_dep])
endif

# The RTP depayloader's payload parser and reassembly (plugin/
# gstrtpmeshwavepayload.c, GLib only): replayed over corpus-rtpdepay/ (seeds
# from make_rtpdepay_corpus.py); with -Dfuzzing=true also a libFuzzer binary:
# build/tests/fuzz/fuzz_rtpdepay tests/fuzz/corpus-rtpdepay
fuzz_glib_dep = dependency('glib-2.0', required : false)
if fuzz_glib_dep.found()
  rtpdepay_sources = ['fuzz_rtpdepay.c',
                      files('../../plugin/gstrtpmeshwavepayload.c')]
  rtpdepay_inc = include_directories('../../plugin')
  rtpdepay_replay = executable('fuzz_replay_rtpdepay', rtpdepay_sources,
    'replay.c', include_directories : rtpdepay_inc,
    dependencies : [meshwave_dep, fuzz_glib_dep])
  test('fuzz-replay-rtpdepay', rtpdepay_replay,
    args : [meson.current_source_dir() / 'corpus-rtpdepay'],
    suite : ['robustness', 'rtp'], timeout : 120)
  if get_option('fuzzing')
    executable('fuzz_rtpdepay', rtpdepay_sources,
      include_directories : rtpdepay_inc,
      c_args : ['-fsanitize=fuzzer'], link_args : ['-fsanitize=fuzzer'],
      dependencies : [meshwave_dep, fuzz_glib_dep])
  endif
endif
