#!/usr/bin/env bash
# Remakes the case's colour layers with the project's own renderer and EXR writer:
#   testbench/regress_bittrue/phantom_colour_layers/make_layers.sh BUILD_DIR
# layer_in.exr and layer_back.exr are functional renders (RGBA premultiplied, [0, 1]) of
# layer_in.yaml and layer_back.yaml at the case's image size (32x32). Remaking them changes the
# case's digest only if the renderer's output changed.
set -euo pipefail
build=${1:?usage: make_layers.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
for l in in back; do
  "$build/vpsim" render "$here/layer_$l.yaml" --mode functional --no-png -o "$here/layer_$l.exr" >/dev/null
done
