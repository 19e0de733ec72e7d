# meshrender tests: frames rendered offscreen (DISPLAY unset, no GPU) and
# compared with ref/*.png by PSNR >= 40 dB (PSNR_THRESHOLD_DB in
# test_render.c). A failed comparison leaves NAME-actual.png and
# NAME-diff.png in this build directory. To regenerate the references, on
# purpose, and then look at them before committing:
#   MESHWAVE_UPDATE_REFERENCES=1 meson test -C build --suite render
# `meson test -C build --benchmark --suite render` prints the render speed,
# and `test_render --dump` writes 640x480 frames here for a person to look at.
gstapp_dep = dependency('gstreamer-app-1.0', version : '>= 1.20', required : false)
if not gstapp_dep.found()
  warning('gstreamer-app-1.0 not found: no render tests')
  subdir_done()
endif

test_render = executable('test_render', 'test_render.c',
  meson.project_source_root() / 'plugin' / 'gstmeshcommon.c',
  include_directories : include_directories('../../plugin'),
  c_args : ['-DREF_DIR="@0@"'.format(meson.current_source_dir() / 'ref'),
            '-DOUT_DIR="@0@"'.format(meson.current_build_dir())],
  dependencies : [meshwave_dep, gst_dep, gstapp_dep, gstvideo_dep, libm])

render_cases = ['reference', 'formats', 'orientation', 'wireframe', 'two-sided',
  'robustness', 'lifecycle', 'parallel', 'caps-change', 'camera', 'no-topology', 'display',
  'cloth', 'testsrc', 'follow']

# The build-tree plugin only, and one registry per test: they run in parallel.
foreach case : render_cases
  env = environment()
  env.set('GST_PLUGIN_PATH', plugin_dir)
  env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-@0@.bin'.format(case))
  env.set('MESHWAVE_SOURCE', meson.project_source_root())
  env.set('MESHWAVE_DATA', shared_data)
  test('render-' + case, test_render, args : [case], env : env, suite : 'render',
    depends : gstmeshwave, timeout : 120, workdir : meson.current_build_dir())
endforeach

bench_env = environment()
bench_env.set('GST_PLUGIN_PATH', plugin_dir)
bench_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-bench.bin')
benchmark('render-fps', test_render, args : ['--bench'], env : bench_env,
  suite : 'render', depends : gstmeshwave, timeout : 300)

# Rendered quality of decoded streams (tests/render/test_decoded_psnr.py,
# threshold and why in it and in doc/results.md), and the paper-figure
# script at a small size (examples/paper_figures.py).
fig_python = find_program('python3', required : false)
fig_sh = find_program('sh', required : false)
if fig_python.found() and fig_sh.found()
  foreach fig_test : [['decoded-psnr', fig_python, [files('test_decoded_psnr.py'),
                         '--meshwave', meshwave_exe, '--plugin-path', plugin_dir,
                         '--workdir', meson.current_build_dir() / 'tmp-decoded-psnr']],
                      ['paper-figures', fig_sh, [files('test_paper_figures.sh'),
                         meshwave_exe, plugin_dir,
                         meson.current_build_dir() / 'tmp-paper-figures']]]
    fig_env = environment()
    fig_env.set('GST_PLUGIN_PATH', plugin_dir)
    fig_env.set('MESHWAVE_SOURCE', meson.project_source_root())
    fig_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-@0@.bin'.format(fig_test[0]))
    test('render-' + fig_test[0], fig_test[1], args : fig_test[2], env : fig_env,
      suite : 'render', depends : gstmeshwave, timeout : 300,
      workdir : meson.current_build_dir())
  endforeach
endif
