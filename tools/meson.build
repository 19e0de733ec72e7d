# Scenes come in through Assimp, a C++ library: the tool links it, never
# the codec library (doc/formats.md says why).
assimp_dep = dependency('assimp', version : '>=5.0', required : get_option('assimp'))
import_src = assimp_dep.found() ? 'import_assimp.c' : 'import_none.c'

meshwave_exe = executable('meshwave',
  'meshwave.c',     # dispatch and overall usage
  'cli_util.c',     # messages, options, strict numbers, progress, paths, JSON
  'mwvread.c',      # .mwv records from a FILE*, bounded memory
  'source.c',       # frames from pc2 / mdd / obj / obj sequence / mwv
  'sink.c',         # frames to pc2 / mdd / obj / obj sequence
  'output.c',       # temporaries renamed over the targets on success
  import_src,       # scenes baked to frames (Assimp, or a stub that says it is missing)
  'gltf_write.c',   # frames to glTF 2.0 morph targets
  'cmd_encode.c',
  'cmd_decode.c',   # decode and convert
  'cmd_info.c',
  'cmd_compare.c',
  'cmd_simulate.c',
  dependencies : [meshwave_dep, assimp_dep], install : true)
subdir('bench')
