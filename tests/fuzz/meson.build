# Fuzz targets. Each is always built into a replay driver that runs its
# corpus (corpus/NAME) and its past crashes (crashers/NAME) as the test
# fuzz-replay-NAME; with -Dfuzzing=true (clang) also as a libFuzzer binary
# fuzz_NAME. doc/fuzzing.md has the campaign commands.
# Each target: name : [sources, c_args, dependencies besides meshwave].
fs = import('fs')
fuzz_targets = {
  'decoder' : [['fuzz_decoder.c'], [], []],
  'pc2' : [['fuzz_reader.c'], ['-DFUZZ_FORMAT=\'p\''], []],
  'mdd' : [['fuzz_reader.c'], ['-DFUZZ_FORMAT=\'m\''], []],
  'obj' : [['fuzz_reader.c'], ['-DFUZZ_FORMAT=\'o\''], []],
  'roundtrip' : [['fuzz_roundtrip.c'], [], []],
}
# The RTP depayloader's payload parser and reassembly
# (plugin/gstrtpmeshwavepayload.c, GLib only); seeds from
# make_rtpdepay_corpus.py.
fuzz_glib_dep = dependency('glib-2.0', required : false)
if fuzz_glib_dep.found()
  fuzz_targets += {'rtpdepay' : [['fuzz_rtpdepay.c', files('../../plugin/gstrtpmeshwavepayload.c')],
                                 ['-I' + meson.project_source_root() / 'plugin'], [fuzz_glib_dep]]}
endif

if get_option('fuzzing') and cc.get_id() != 'clang'
  error('-Dfuzzing=true needs clang: CC=clang meson setup ...')
endif
# The instrumented library calls into libFuzzer, which only the fuzz
# executables link.
if get_option('fuzzing') and get_option('b_lundef')
  error('-Dfuzzing=true needs -Db_lundef=false')
endif

foreach name, t : fuzz_targets
  replay = executable('fuzz_replay_' + name, t[0], 'replay.c', c_args : t[1],
    dependencies : [meshwave_dep] + t[2])
  replay_args = [meson.current_source_dir() / 'corpus' / name]
  if fs.is_dir('crashers' / name)
    replay_args += meson.current_source_dir() / 'crashers' / name
  endif
  test('fuzz-replay-' + name, replay, args : replay_args, suite : 'robustness',
    timeout : 300)
  if get_option('fuzzing')
    executable('fuzz_' + name, t[0], c_args : t[1] + ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'], dependencies : [meshwave_dep] + t[2])
  endif
endforeach
