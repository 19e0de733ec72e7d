# Every test has a suite, so that `meson test --suite NAME` picks a part.
shared_data = meson.project_source_root() / '..' / 'shared' / 'data'
test_env = environment()
test_env.set('MESHWAVE_DATA', shared_data)
test_env.set('MESHWAVE_BUILD', meson.project_build_root())
test_env.set('MESHWAVE_SOURCE', meson.project_source_root())

unit_tests = {
  'bspline' : 'wavelet',
  'layout' : 'wavelet',
  'entropy' : 'entropy',
  'bitio' : 'entropy',
  'meshio' : 'meshio',
  'metrics' : 'meshio',
  'simulate' : 'simulate',
  'codec' : 'codec',
  'stream' : 'codec',
  'settings' : 'codec',
  'golden' : 'codec',
  'encoder_input' : 'codec',
  'truncation' : 'robustness',
  'dsp' : 'dsp',
  'dense' : 'robustness',
  'threads' : 'threads',
  'conceal' : 'codec',
  'long' : 'robustness',
}

# test_codec encodes the cloth and the real sequences dozens of times, each
# default encode with its level and cut miniatures: about 10 s in a release
# build, 210 s under the sanitizers (run-all.sh's build-asan).
foreach name, suite : unit_tests
  exe = executable('test_' + name, 'test_' + name + '.c',
    dependencies : [meshwave_internal_dep])
  # test_dense takes seconds (about 20 s under the sanitizers), test_layout
  # and test_long about 4 s (16 s and 32 s); a quadratic step takes minutes
  # there and hits its timeout.
  test(name, exe, suite : suite, env : test_env,
    timeout : {'codec' : 900, 'dense' : 120, 'layout' : 60, 'long' : 60,
      'threads' : 600}.get(name, 300),
    workdir : meson.current_build_dir())
endforeach

subdir('cli')
subdir('fuzz')

if have_plugin
  gstcheck_dep = dependency('gstreamer-check-1.0', required : false)
  # Under AddressSanitizer the plugin is instrumented, and GStreamer's own
  # programs (gst-plugin-scanner, gst-inspect-1.0) can load it only with
  # the sanitizer runtimes preloaded. Leak reports need the slow unwinder
  # to see through GLib's frames, which the suppressions (lsan.supp) match;
  # ubsan.supp names GStreamer's unaligned byte readers.
  # This is set up for gcc, whose runtimes are shared libraries (clang
  # links its own into each executable).
  gst_sanitizer_env = {}
  if get_option('b_sanitize').contains('address') and cc.get_id() != 'gcc'
    warning('the GStreamer tests under the sanitizers are set up for gcc only')
  elif get_option('b_sanitize').contains('address')
    runtimes = ['asan']
    if get_option('b_sanitize').contains('undefined')
      runtimes += 'ubsan'
    endif
    preload = []
    foreach rt : runtimes
      preload += run_command(cc.cmd_array(), '-print-file-name=lib@0@.so'.format(rt),
        check : true).stdout().strip()
    endforeach
    gst_sanitizer_env = {
      'LD_PRELOAD' : ' '.join(preload),
      'GST_PLUGIN_SCANNER' : meson.current_source_dir() / 'gst' / 'asan-scanner.sh',
      'MW_GST_PLUGIN_SCANNER' : gst_dep.get_variable(pkgconfig : 'pluginscannerdir') / 'gst-plugin-scanner',
      'LSAN_OPTIONS' : 'suppressions=' + meson.current_source_dir() / 'lsan.supp' +
        ':fast_unwind_on_malloc=0:print_suppressions=0',
      'UBSAN_OPTIONS' : 'suppressions=' + meson.current_source_dir() / 'ubsan.supp' +
        ':halt_on_error=1:print_stacktrace=1',
    }
  endif
  subdir('gst')
  subdir('rtp')
  if have_renderer
    # The README's pipelines (examples/pipelines.sh), run and checked.
    test('pipelines', find_program('examples/check_pipelines.sh'),
      args : [meson.project_source_root(), meson.project_build_root()],
      env : {'GST_REGISTRY' : meson.current_build_dir() / 'registry-pipelines.bin'},
      depends : [gstmeshwave, meshwave_exe], suite : 'examples', timeout : 300)
    # Every gst-launch-1.0 line of the README and doc/ (doc/elements.md is
    # the elements' own doc), run with bounded sinks and sources.
    test('doc-examples', find_program('examples/doc_examples.py'),
      args : [meson.project_source_root(), meson.project_build_root(), shared_data],
      env : {'GST_REGISTRY' : meson.current_build_dir() / 'registry-doc-examples.bin'},
      depends : [gstmeshwave, meshwave_exe], suite : 'examples', timeout : 600)
  endif
  if have_renderer
    subdir('render')
  endif
endif
