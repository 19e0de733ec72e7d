# Every test has a suite, so that `meson test --suite NAME` picks a part.
shared_data = meson.project_source_root() / '..' / 'shared' / 'data'
test_env = environment()
test_env.set('MESHWAVE_DATA', shared_data)
test_env.set('MESHWAVE_BUILD', meson.project_build_root())
test_env.set('MESHWAVE_SOURCE', meson.project_source_root())

unit_tests = {
  'bspline' : 'wavelet',
  'entropy' : 'entropy',
  'bitio' : 'entropy',
  'meshio' : 'meshio',
  'metrics' : 'meshio',
  'simulate' : 'simulate',
  'codec' : 'codec',
  'stream' : 'codec',
  'golden' : 'codec',
  'truncation' : 'robustness',
  'dense' : 'robustness',
}

# test_codec encodes the cloth and the real sequences dozens of times, each
# default encode with its level and cut miniatures: about 10 s in a release
# build, 210 s under the sanitizers (run-all.sh's build-asan).
foreach name, suite : unit_tests
  exe = executable('test_' + name, 'test_' + name + '.c',
    dependencies : [meshwave_internal_dep])
  # test_dense takes seconds (30 s under the sanitizers); a quadratic
  # setup step takes minutes there and hits its timeout.
  test(name, exe, suite : suite, env : test_env,
    timeout : {'codec' : 900, 'dense' : 120}.get(name, 300),
    workdir : meson.current_build_dir())
endforeach

subdir('cli')
subdir('fuzz')

if have_plugin
  gstcheck_dep = dependency('gstreamer-check-1.0', required : false)
  subdir('gst')
  subdir('rtp')
  if have_renderer
    # The README's pipelines (examples/pipelines.sh), run and checked.
    test('pipelines', find_program('examples/check_pipelines.sh'),
      args : [meson.project_source_root(), meson.project_build_root()],
      env : {'GST_REGISTRY' : meson.current_build_dir() / 'registry-pipelines.bin'},
      depends : [gstmeshwave, meshwave_exe], suite : 'examples', timeout : 300)
  endif
  if have_renderer
    subdir('render')
  endif
endif
