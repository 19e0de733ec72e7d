# Command-line tool tests: shell scripts that drive the built meshwave.
# Each gets the executable and a scratch directory in the build tree.
bash = find_program('bash', required : false)
python3 = find_program('python3', required : false)

cli_tests = [
  'usage',      # exit 2 on usage errors, --help, --version
  'errors',     # exit 1 naming the file: missing, corrupt, truncated input
  'simulate',   # simulate's counts; convert pc2 <-> mdd <-> obj is lossless
  'roundtrip',  # encode / decode quality, settings, formats
  'info',       # info --json and --schedule
  'truncate',   # decode --truncate with wait and play
  'stdio',      # '-' as input and output
  'data',       # the shared cow sequence, when present (else skipped)
  'outputs',    # old files stay whole on every failure; output = input refused
  'checks',     # non-finite input, undefined metrics, --topology, setting bounds
  'gltf',       # glTF output passes the Khronos validator and plays the frames
]

if bash.found() and python3.found()
  foreach name : cli_tests
    test('cli-' + name, bash,
      args : [files(name + '.sh'), meshwave_exe, meson.current_build_dir() / 'tmp-' + name],
      suite : 'cli', env : test_env, timeout : 300,
      workdir : meson.current_build_dir())
  endforeach
endif

# Scenes baked through Assimp against the files' own numbers (skipped
# without Assimp or assimp-testmodels).
if python3.found()
  test('cli-scenes', python3,
    args : [files('scenes.py'), meshwave_exe, meson.current_build_dir() / 'tmp-scenes'],
    suite : 'cli', env : test_env, timeout : 300,
    workdir : meson.current_build_dir())
endif
