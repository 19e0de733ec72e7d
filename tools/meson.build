meshwave_exe = executable('meshwave',
  'meshwave.c',     # dispatch and overall usage
  'cli_util.c',     # messages, options, strict numbers, progress, paths, JSON
  'mwvread.c',      # .mwv records from a FILE*, bounded memory
  'source.c',       # frames from pc2 / mdd / obj / obj sequence / mwv
  'sink.c',         # frames to pc2 / mdd / obj / obj sequence
  'output.c',       # temporaries renamed over the targets on success
  'cmd_encode.c',
  'cmd_decode.c',   # decode and convert
  'cmd_info.c',
  'cmd_compare.c',
  'cmd_simulate.c',
  dependencies : [meshwave_dep], install : true)
subdir('bench')
