# RTP tests (suite "rtp"): rtpmeshwavepay / rtpmeshwavedepay with GstHarness
# (the depayloader's memory bound against a hostile sender among them),
# loss and late joiners through the whole chain, lip sync and PLI over
# rtpbin on loopback UDP, narrow links, two RTSP viewers of
# examples/rtsp-server.c, and the example scripts. Every socket is on
# 127.0.0.1 and binds port 0 (the scripts derive theirs from the PID), so
# that tests running in parallel cannot collide; every wait has a timeout.
if have_rtp_elements and gstcheck_dep.found()
  rtp_test_env = {
    'MESHWAVE_DATA' : shared_data,
    'MESHWAVE_BUILD' : meson.project_build_root(),
    'MESHWAVE_SOURCE' : meson.project_source_root(),
    'GST_PLUGIN_PATH' : plugin_dir,
    'CK_DEFAULT_TIMEOUT' : '240',
  }
  rtp_test_deps = [gstcheck_dep, gst_dep, gstbase_dep, gstrtp_dep, gstvideo_dep,
                   dependency('gio-2.0'), meshwave_dep, libm]

  # name : [timeout in seconds, run alone (live, timing-sensitive)]
  rtp_tests = {
    'payload' : [120, false],
    'loss' : [600, false],
    'rtpbin' : [300, true],
    'bandwidth' : [600, true],
  }

  # The RTSP test runs examples/rtsp-server.c, built here too because
  # examples/ comes after tests/ in the build.
  rtsp_dep = dependency('gstreamer-rtsp-server-1.0', version : '>= 1.20',
    required : false)
  rtsp_server_path = ''
  rtsp_depends = []
  if rtsp_dep.found()
    rtsp_server_exe = executable('rtsp-server', '../../examples/rtsp-server.c',
      dependencies : [rtsp_dep, gst_dep])
    rtsp_server_path = rtsp_server_exe.full_path()
    rtsp_depends = [rtsp_server_exe]
    rtp_tests += {'rtsp' : [300, true]}
  endif

  foreach name, opts : rtp_tests
    exe = executable('test_rtp_' + name, 'test_' + name + '.c',
      include_directories : include_directories('../../plugin'),
      # libcheck's macros are not ISO C and gstcheck.h shadows: keep
      # -Wall -Wextra only, as tests/gst does.
      override_options : ['warning_level=2'],
      c_args : cc.get_supported_arguments(['-Wno-shadow']),
      dependencies : rtp_test_deps)
    env = environment(rtp_test_env + {
      'GST_REGISTRY' : meson.current_build_dir() / 'registry-' + name + '.bin',
      'RTSP_SERVER' : rtsp_server_path})
    # The RTSP, lip-sync and narrow-link tests depend on live timing:
    # retried once (retry-once.sh says why).
    timing = name in ['rtsp', 'rtpbin', 'bandwidth']
    test(name, timing ? find_program('retry-once.sh') : exe,
      args : timing ? [exe.full_path()] : [], suite : 'rtp', env : env,
      timeout : timing ? 2 * opts[0] : opts[0],
      is_parallel : not opts[1], depends : [gstmeshwave, exe] + rtsp_depends,
      workdir : meson.current_build_dir())
  endforeach

  # The example lines of doc/rtp.md, run as the scripts in examples/.
  env = environment(rtp_test_env + {
    'GST_REGISTRY' : meson.current_build_dir() / 'registry-examples.bin'})
  test('examples', find_program('examples.sh'),
    args : [meson.project_source_root(), meson.project_build_root(),
            rtsp_server_path],
    suite : 'rtp', env : env, timeout : 120, is_parallel : false,
    depends : [gstmeshwave] + rtsp_depends)
endif
