project('meshwave', 'c',
  version : '0.2.0',
  license : 'BSD-2-Clause',
  meson_version : '>= 0.63',
  default_options : ['c_std=c11', 'warning_level=3', 'buildtype=debugoptimized',
                     'b_ndebug=if-release'])

cc = meson.get_compiler('c')

# The version lives in meshwave.h; the build refuses to drift from it.
header_version = run_command('sh', '-c',
  'sed -n "s/^#define MW_VERSION_\\(MAJOR\\|MINOR\\|PATCH\\) \\([0-9]*\\)/\\2/p" "$1" | paste -sd.',
  'sh', files('lib/include/meshwave/meshwave.h'), check : true).stdout().strip()
if header_version != meson.project_version()
  error('meson.build version @0@ differs from meshwave.h @1@'.format(
        meson.project_version(), header_version))
endif

# Streams must decode to the same floats on every machine: no fused
# multiply-adds the source did not ask for.
add_project_arguments(cc.get_supported_arguments(['-ffp-contract=off', '-Wshadow',
  '-Wmissing-prototypes', '-Wstrict-prototypes', '-Wno-unused-parameter']), language : 'c')

libm = cc.find_library('m', required : false)

subdir('lib')
subdir('tools')
have_plugin = false
have_renderer = false
if get_option('plugin').allowed()
  subdir('plugin')
endif
if get_option('tests')
  subdir('tests')
endif
subdir('examples')
