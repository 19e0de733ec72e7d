#!/usr/bin/env python3
"""Writes the decoder target's small current-format seeds into
corpus/decoder (or DIR): one short stream of a 9-vertex wave per feature,
so that a campaign's inputs stay small and every execution cheap. The
older formats' seeds (v1-*, v2-*, v3-*) and dense-topology.mwv are kept files,
not written here (doc/fuzzing.md).
usage: decoder_seeds.py MESHWAVE [DIR]"""
import os, struct, subprocess, sys, tempfile

tool = sys.argv[1]
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), 'corpus', 'decoder')


def run(*args):
    subprocess.run([tool, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def frames(path):
    with open(path, 'rb') as f:
        d = f.read()
    nv, nf = struct.unpack('<i', d[16:20])[0], struct.unpack('<i', d[28:32])[0]
    return d[:32], [list(struct.unpack('<%df' % (3 * nv), d[32 + 12 * nv * t:32 + 12 * nv * (t + 1)]))
                    for t in range(nf)]


with tempfile.TemporaryDirectory() as tmp:
    w = lambda name: os.path.join(tmp, name)
    run('simulate', 'wave', '-o', w('w24.pc2'), '--frames', '24', '--resolution', '9')
    run('simulate', 'wave', '-o', w('w60.pc2'), '--frames', '60', '--resolution', '9')
    run('simulate', 'wave', '-o', w('w36.pc2'), '--frames', '60', '--resolution', '36')
    run('simulate', 'wave', '-o', w('w134.pc2'), '--frames', '134', '--resolution', '9')
    # Busy for 16 frames, then a slow drift: the planner cuts it in two.
    head, fr = frames(w('w134.pc2'))
    calm = [[a + (b - a) * 0.05 * (t - 16) / 134 for a, b in zip(fr[60], fr[61])] for t in range(16, 150)]
    cut = [fr[4 * t] for t in range(16)] + calm
    with open(w('cut.pc2'), 'wb') as f:
        f.write(head[:28] + struct.pack('<i', len(cut)))
        f.write(b''.join(struct.pack('<%df' % len(v), *v) for v in cut))
    os.link(w('w134.obj'), w('cut.obj'))
    seeds = {
        'default': ('w24', []),
        'effort1': ('w24', ['--effort', '1']),
        'paper': ('w24', ['--profile', 'paper']),
        'acceleration-df': ('w24', ['--profile', 'paper', '--prefilter', 'acceleration',
                                    '--order', 'depth-first']),
        'progressive-velocity': ('w24', ['--prefilter', 'velocity', '--order', 'progressive',
                                         '--segment', '8']),
        'segments': ('w24', ['--segment', '8']),
        'levels1': ('w24', ['--levels', '1', '--segment', '10']),
        'keys': ('w60', ['--segment', '20']),
        # 36 vertices in 200-byte packets: nodes split by vertex range.
        'keys-split': ('w36', ['--segment', '20', '--packet-bytes', '200']),
        'cut': ('cut', []),
    }
    os.makedirs(out, exist_ok=True)
    for name, (src, args) in seeds.items():
        run('encode', w(src + '.pc2'), '-o', os.path.join(out, name + '.mwv'), *args)
