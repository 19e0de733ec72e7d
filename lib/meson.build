lib_sources = files(
  'src/version.c',     # version, error strings
  'src/bitio.c',       # byte and bit readers and writers
  'src/record.c',      # .mwv record framing and CRC
  'src/rangecoder.c',  # adaptive binary range coder (default profile)
  'src/huffman.c',     # canonical Huffman (paper profile)
  'src/bigbuf.c',      # large work buffers (huge pages where offered)
  'src/filter.c',      # position / velocity / acceleration pre-filters
  'src/bspline.c',     # cubic B-spline wavelets on the interval
  'src/quant.c',       # thresholds and quantisers
  'src/order.c',       # node supports and transmission orders
  'src/topology.c',    # vertex traversal, neighbours, topology coding
  'src/keyframe.c',    # the positions a segment starts from
  'src/coefcode.c',    # coding of coefficient nodes (both profiles)
  'src/packet.c',      # packet syntax
  'src/encoder.c',
  'src/decoder.c',
  'src/anim.c',        # mw_anim, file dispatch
  'src/meshio_pc2.c',
  'src/meshio_mdd.c',
  'src/meshio_obj.c',
  'src/metrics.c',
  'src/cloth.c',       # the paper's cloth drape
  'src/patterns.c',    # mw_sim: pattern dispatch and analytic patterns
)

lib_inc = include_directories('include')

lib_args = ['-DMW_BUILDING_LIBRARY']
# A fuzzing build instruments the library too, so that the fuzzer sees the
# decoder's coverage and not only its own driver's.
if get_option('fuzzing')
  lib_args += '-fsanitize=fuzzer-no-link'
endif
if cc.has_header_symbol('sys/mman.h', 'MADV_HUGEPAGE', prefix : '#define _DEFAULT_SOURCE')
  lib_args += '-DMW_HAVE_MADV_HUGEPAGE'
endif

libmeshwave = library('meshwave', lib_sources,
  include_directories : lib_inc,
  c_args : lib_args,
  gnu_symbol_visibility : 'hidden',
  dependencies : [libm],
  version : meson.project_version(),
  install : true)

# Tests reach internals by linking the library's objects directly; everything
# else uses the public API through meshwave_dep.
libmeshwave_internal = static_library('meshwave_internal',
  objects : libmeshwave.extract_all_objects(recursive : false))
meshwave_internal_dep = declare_dependency(link_with : libmeshwave_internal,
  include_directories : [lib_inc, include_directories('src')], dependencies : [libm])

meshwave_dep = declare_dependency(link_with : libmeshwave,
  include_directories : lib_inc, dependencies : [libm])

install_headers('include/meshwave/meshwave.h', 'include/meshwave/meshio.h',
  'include/meshwave/simulate.h', 'include/meshwave/export.h', subdir : 'meshwave')

pkg = import('pkgconfig')
pkg.generate(libmeshwave, name : 'meshwave',
  description : 'Streaming wavelet codec for animated meshes')
