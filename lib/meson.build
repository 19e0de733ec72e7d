# One folder per stage; arrows only go down: encode/ and decode/ use
# entropy/, quant/, transform/, dsp/ and common/, never each other. doc/codec.md
# opens with the map.
lib_sources = files(
  'src/common/version.c',      # version, error strings
  'src/common/bitio.c',        # byte and bit readers and writers
  'src/common/record.c',       # .mwv record framing and CRC
  'src/common/bigbuf.c',       # large work buffers (huge pages where offered)
  'src/common/packet.c',       # packet syntax
  'src/common/slab.c',         # pools of equal blocks cut from big slabs
  'src/common/workers.c',      # worker threads for the encoder's and decoder's pools
  'src/dsp/dsp.c',             # the hot loops' table: C versions, then SIMD twins
  'src/dsp/cpu.c',             # what the CPU offers them
  'src/dsp/x86.c',             # the AVX2 and AVX-512 twins
  'src/transform/filter.c',    # position / velocity / acceleration pre-filters
  'src/transform/bspline.c',   # cubic B-spline wavelets on the interval
  'src/transform/order.c',     # node supports and transmission orders
  'src/quant/quant.c',         # thresholds and quantisers
  'src/entropy/rangecoder.c',  # adaptive binary range coder (default profile)
  'src/entropy/huffman.c',     # canonical Huffman (paper profile)
  'src/entropy/topology.c',    # vertex traversal, neighbours, topology coding
  'src/entropy/keyframe.c',    # the positions a segment starts from
  'src/entropy/coefcode.c',    # coding of coefficient nodes (both profiles)
  'src/encode/encoder.c',      # the encoder's API, frame buffer, header and END
  'src/encode/settings.c',     # bounds of mw_encoder_settings
  'src/encode/plan.c',         # segment cuts and levels, measured on miniatures
  'src/encode/segment.c',      # one segment at given levels and error
  'src/encode/ratecontrol.c',  # the step that meets the error or bit rate
  'src/encode/steps.c',        # steps along time
  'src/encode/quantiser.c',    # node steps, nearest and predictive quantisers
  'src/encode/packetize.c',    # nodes into packets, KEY packets
  'src/encode/threads.c',      # batches of frames coded side by side
  'src/decode/decoder.c',      # API, header, packets in, frames out
  'src/decode/segments.c',     # segments held, their blocks, their release
  'src/decode/nodes.c',        # a NODES packet into its segment
  'src/decode/refs.c',         # chained packets: references, stand-ins, waiting
  'src/decode/vmask.c',        # bitmaps of vertex positions received
  'src/decode/synth.c',        # a frame summed from its nodes
  'src/decode/threads.c',      # packets decoded ahead by worker threads
  'src/decode/conceal.c',      # predictions for what was lost
  'src/io/anim.c',             # mw_anim, file dispatch
  'src/io/meshio_pc2.c',
  'src/io/meshio_mdd.c',
  'src/io/meshio_obj.c',
  'src/io/metrics.c',
  'src/sim/cloth.c',           # the paper's cloth drape
  'src/sim/patterns.c',        # mw_sim: pattern dispatch and analytic patterns
)

threads_dep = dependency('threads')
lib_inc = include_directories('include')
lib_src_inc = include_directories('src')

lib_args = ['-DMW_BUILDING_LIBRARY']
# A fuzzing build instruments the library too, so that the fuzzer sees the
# decoder's coverage and not only its own driver's.
# Its arithmetic kernels are left out (tests/fuzz/coverage-ignore.txt).
if get_option('fuzzing')
  lib_args += ['-fsanitize=fuzzer-no-link', '-fsanitize-coverage-ignorelist=' +
    meson.project_source_root() / 'tests' / 'fuzz' / 'coverage-ignore.txt']
endif
if cc.has_header_symbol('sys/mman.h', 'MADV_HUGEPAGE', prefix : '#define _DEFAULT_SOURCE')
  lib_args += '-DMW_HAVE_MADV_HUGEPAGE'
endif

libmeshwave = library('meshwave', lib_sources,
  include_directories : [lib_inc, lib_src_inc],
  c_args : lib_args,
  gnu_symbol_visibility : 'hidden',
  dependencies : [libm, threads_dep],
  version : meson.project_version(),
  install : true)

# Tests reach internals by linking the library's objects directly; everything
# else uses the public API through meshwave_dep.
libmeshwave_internal = static_library('meshwave_internal',
  objects : libmeshwave.extract_all_objects(recursive : false))
meshwave_internal_dep = declare_dependency(link_with : libmeshwave_internal,
  include_directories : [lib_inc, lib_src_inc], dependencies : [libm, threads_dep])

meshwave_dep = declare_dependency(link_with : libmeshwave,
  include_directories : lib_inc, dependencies : [libm])

install_headers('include/meshwave/meshwave.h', 'include/meshwave/meshio.h',
  'include/meshwave/simulate.h', 'include/meshwave/export.h', subdir : 'meshwave')

pkg = import('pkgconfig')
pkg.generate(libmeshwave, name : 'meshwave',
  description : 'Streaming wavelet codec for animated meshes')
