# meshwave-bench: the codec against its peers (doc/bench.md).
# Every peer is optional; -Dbench_peers=enabled makes them all required,
# disabled leaves meshwave alone.
peers_opt = get_option('bench_peers')

bench_sources = files(
  'bench.c',          # options, the forked runner, smoke checks
  'util.c',           # streams, the playback schedule, timers
  'inputs.c',         # files, the cloth and the wave
  'report.c',         # Markdown and JSON
  'codec_meshwave.c', # meshwave, default and paper profile
  'codec_gltfpack.c', # gltfpack on our .glb, when it is installed
)
bench_deps = [meshwave_dep, libm]
bench_args = ['-DMWB_SOURCE_ROOT="@0@"'.format(meson.project_source_root()),
              '-DMWB_MESHWAVE_CLI="@0@"'.format(meshwave_exe.full_path())]
bench_found = []
bench_needs_cpp = false

zstd_dep = dependency('libzstd', required : peers_opt)
if zstd_dep.found()
  bench_sources += files('codec_zstd.c')
  bench_deps += zstd_dep
  bench_args += '-DMWB_HAVE_ZSTD'
  bench_found += 'zstd ' + zstd_dep.version()
endif

# meshoptimizer has no pkg-config file on Debian; it is C++ inside, so the
# link needs the C++ runtime. Its codec here is followed by zstd.
meshopt_dep = cc.find_library('meshoptimizer', required : peers_opt,
  has_headers : ['meshoptimizer.h'])
if meshopt_dep.found() and zstd_dep.found()
  bench_sources += files('codec_meshopt.c')
  bench_deps += meshopt_dep
  bench_args += '-DMWB_HAVE_MESHOPT'
  bench_found += 'meshoptimizer'
  bench_needs_cpp = true
endif

# Draco is C++ only: a small shim gives it a C face.
have_cpp = add_languages('cpp', native : false, required : peers_opt.enabled())
draco_dep = dependency('draco', required : peers_opt)
if draco_dep.found() and have_cpp
  bench_sources += files('codec_draco.c', 'draco_shim.cpp')
  bench_deps += draco_dep
  bench_args += '-DMWB_HAVE_DRACO'
  bench_found += 'draco ' + draco_dep.version()
  bench_needs_cpp = true
elif draco_dep.found()
  message('bench: draco found but no C++ compiler; skipped')
endif

zfp_dep = cc.find_library('zfp', required : peers_opt, has_headers : ['zfp.h'])
if zfp_dep.found()
  bench_sources += files('codec_zfp.c')
  bench_deps += zfp_dep
  bench_args += '-DMWB_HAVE_ZFP'
  bench_found += 'zfp'
endif

bench_link_language = 'c'
if bench_needs_cpp
  if have_cpp
    bench_link_language = 'cpp'
  else
    bench_deps += cc.find_library('stdc++', required : true)
  endif
endif

meshwave_bench_exe = executable('meshwave-bench', bench_sources,
  c_args : bench_args,
  cpp_args : bench_args,
  override_options : ['cpp_std=c++17'],
  dependencies : bench_deps,
  link_language : bench_link_language,
  install : false)

message('meshwave-bench peers: ' + (bench_found.length() > 0 ? ', '.join(bench_found) : 'none'))

if get_option('tests')
  # Seconds on tiny inputs; checks that everything ran and that the figures
  # are sane. Timings are printed, never asserted.
  test('bench-smoke', meshwave_bench_exe,
    args : ['--smoke', '--quiet'],
    suite : 'bench', timeout : 300,
    workdir : meson.current_build_dir())
endif
