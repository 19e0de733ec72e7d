# GStreamer element tests (suite "gst"): gst-check against the plugin in the
# build tree. GST_PLUGIN_PATH points at it and every test has its own
# registry file, so that nothing is read from or written to the user's.
gst_test_env = {
  'MESHWAVE_DATA' : shared_data,
  'MESHWAVE_BUILD' : meson.project_build_root(),
  'MESHWAVE_SOURCE' : meson.project_source_root(),
  'GST_PLUGIN_PATH' : plugin_dir,
  'CK_DEFAULT_TIMEOUT' : '120',
} + gst_sanitizer_env

gst_tests = ['meshtestsrc', 'meshcacheparse', 'objparse', 'meshcacheenc',
             'properties']

if gstcheck_dep.found()
  foreach name : gst_tests
    exe = executable('test_gst_' + name, 'test_' + name + '.c',
      include_directories : include_directories('../../plugin'),
      # gstmeshcommon.c is compiled in for the event and caps helpers.
      sources : files('../../plugin/gstmeshcommon.c'),
      # libcheck's macros (fail_unless without a message, GST_END_TEST;) are
      # not ISO C, and gstcheck.h shadows: keep -Wall -Wextra only.
      override_options : ['warning_level=2'],
      c_args : cc.get_supported_arguments(['-Wno-shadow']),
      dependencies : [gstcheck_dep, gst_dep, gstbase_dep, meshwave_dep])
    env = environment(gst_test_env + {
      'GST_REGISTRY' : meson.current_build_dir() / 'registry-' + name + '.bin'})
    test(name, exe, suite : 'gst', env : env, timeout : 300,
      depends : gstmeshwave,
      workdir : meson.current_build_dir())
  endforeach
endif

gst_inspect = find_program('gst-inspect-1.0', required : false)
if gst_inspect.found()
  env = environment(gst_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-inspect.bin'})
  test('inspect', find_program('inspect.sh'),
    args : [gst_inspect.full_path(), plugin_dir,
            'meshtestsrc', 'meshcacheparse', 'objparse', 'meshcacheenc'],
    suite : 'gst', env : env, depends : gstmeshwave, timeout : 60)
endif

# The codec elements (meshwaveenc, meshwavedec, meshwaveparse) and the
# pipelines through them, when they are built.
if gstcheck_dep.found() and get_option('codec_elements')
  foreach name : ['meshwaveenc', 'meshwavedec', 'meshwaveparse', 'codec_pipelines']
    exe = executable('test_gst_' + name, 'test_' + name + '.c',
      include_directories : include_directories('../../plugin'),
      sources : files('../../plugin/gstmeshcommon.c'),
      override_options : ['warning_level=2'],
      c_args : cc.get_supported_arguments(['-Wno-shadow']),
      dependencies : [gstcheck_dep, gst_dep, gstbase_dep, meshwave_dep])
    env = environment(gst_test_env + {
      'GST_REGISTRY' : meson.current_build_dir() / 'registry-' + name + '.bin'})
    test(name, exe, suite : 'gst', env : env, timeout : 300,
      depends : [gstmeshwave, meshwave_exe],
      workdir : meson.current_build_dir())
  endforeach
endif
if gst_inspect.found() and get_option('codec_elements')
  env = environment(gst_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-inspect-codec.bin'})
  test('inspect-codec', find_program('inspect.sh'),
    args : [gst_inspect.full_path(), plugin_dir,
            'meshwaveenc', 'meshwavedec', 'meshwaveparse'],
    suite : 'gst', env : env, depends : gstmeshwave, timeout : 60)
endif
if gst_inspect.found() and get_option('codec_elements') and have_renderer
  env = environment(gst_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-inspect-video.bin'})
  test('inspect-videodec', find_program('inspect.sh'),
    args : [gst_inspect.full_path(), plugin_dir, 'meshwavevideodec'],
    suite : 'gst', env : env, depends : gstmeshwave, timeout : 60)
endif

# Stock tools (gst-play-1.0, gst-discoverer-1.0, playbin, decodebin) on a
# .mwv and a point cache, and a .mwv stored through a tee (playback.sh).
if get_option('codec_elements') and have_renderer
  env = environment(gst_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-playback.bin'})
  test('playback', find_program('playback.sh'),
    args : [meshwave_exe.full_path(), shared_data, meson.current_build_dir() / 'tmp-playback'],
    suite : 'gst', env : env, depends : [gstmeshwave, meshwave_exe], timeout : 600)
endif

# Stored and served output through the streamheader: multifilesink segment
# files, tcpserversink viewers, segment files over HTTP (stored.sh).
if get_option('codec_elements') and have_renderer
  env = environment(gst_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-stored.bin'})
  test('stored', find_program('stored.sh'),
    args : [meshwave_exe.full_path(), meson.project_source_root(),
            meson.current_build_dir() / 'tmp-stored'],
    suite : 'gst', env : env, depends : [gstmeshwave, meshwave_exe], timeout : 600)
endif
