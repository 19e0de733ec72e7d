# glTF 2.0 output: what decode and convert write passes the Khronos
# glTF-Validator (no error allowed) and plays back the decoded frames.
# Skipped when node or the validator (.ci/install-deps puts it in
# .ci/node_modules) is missing.
. "$(dirname "$0")/common.sh"

V=${GLTF_VALIDATOR_DIR:-${MESHWAVE_SOURCE:-$(dirname "$0")/../..}/.ci/node_modules}
if ! command -v node >/dev/null || [ ! -d "$V/gltf-validator" ]; then
    echo "node or gltf-validator ($V) missing: skipped"
    exit 77
fi
JS=$(dirname "$0")/gltf_validate.js
FRAMES=$(dirname "$0")/gltf_frames.py

run 0 "$MW" simulate cloth --frames 40 -o "$T/cloth.pc2"
run 0 "$MW" encode "$T/cloth.pc2" -o "$T/cloth.mwv"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/cloth.glb"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/cloth.gltf"
run 0 "$MW" decode "$T/cloth.mwv" -o "$T/dec.pc2"
run 0 "$MW" convert "$T/cloth.pc2" -o "$T/raw.glb"
for f in cloth.glb cloth.gltf raw.glb; do
    node "$JS" "$V" "$T/$f" || fail "$f does not validate"
done
python3 "$FRAMES" "$T/cloth.glb" "$T/dec.pc2" || fail "cloth.glb does not play the decoded frames"
python3 "$FRAMES" "$T/cloth.gltf" "$T/dec.pc2" || fail "cloth.gltf does not play the decoded frames"
python3 "$FRAMES" "$T/raw.glb" "$T/cloth.pc2" || fail "raw.glb does not play the input frames"

# A scene through Assimp, when there is one, to glTF.
CUBE=/usr/share/assimp/models/glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf
if [ -f "$CUBE" ] && "$MW" info "$CUBE" >/dev/null 2>&1; then
    run 0 "$MW" convert "$CUBE" -o "$T/cube.glb"
    node "$JS" "$V" "$T/cube.glb" || fail "cube.glb does not validate"
fi

# What we write, read back through Assimp (another glTF reader), is the input.
if "$MW" info "$T/raw.glb" >/dev/null 2>&1; then
    run 0 "$MW" convert "$T/raw.glb" -o "$T/back.pc2"
    run 0 "$MW" compare "$T/cloth.pc2" "$T/back.pc2" --json
    check "$T/out" 'j["frames"] == 40 and j["max_diag"] < 1e-6' "raw.glb read back through Assimp"
fi

# A failed glTF write leaves the old file whole.
echo old >"$T/keep.glb"
run 1 "$MW" decode "$T/missing.mwv" -o "$T/keep.glb"
[ "$(cat "$T/keep.glb")" = old ] || fail "a failed decode replaced keep.glb"
echo ok
