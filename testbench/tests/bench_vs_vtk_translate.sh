#!/usr/bin/env bash
# scripts/bench_vs_vtk.py's scene translation (no VTK needed): the overrides each mode gives
# vpsim, the table points and volume the VTK side gets, the refusal of an unknown mode, and
# that vpsim renders a translated scene (engine shaded, which adds lights, at 256²).
# Usage: bench_vs_vtk_translate.sh <vpsim binary> <project root> [python with PyYAML]
set -u
VPSIM=$1
ROOT=$2
PY=${3:-python3}
B="$ROOT/scripts/bench_vs_vtk.py"
fails=0
check() {  # check "what" text regex
  if printf '%s' "$2" | grep -Eq "$3"; then echo "ok:   $1"; else echo "FAIL: $1: no /$3/"; fails=$((fails + 1)); fi
}
t=$("$PY" "$B" --translate aneurism shaded) || { echo "FAIL: --translate aneurism shaded"; exit 1; }
check "shaded is front-to-back" "$t" '"blend.mode=front_to_back"'
check "shaded keeps the scene's shading" "$t" '"shading.enabled=true"'
check "composite modes terminate as VTK does" "$t" '"early_ray_termination.threshold=0.992218"'
check "the VTK side reads the scene's volume" "$t" '"volume": "../shared/data/aneurism/aneurism.vti"'
check "the table points pass unchanged" "$t" '"domain": "native"'
t=$("$PY" "$B" --translate bonsai mip)
check "mip is mip" "$t" '"blend.mode=mip"'
check "mip of alpha" "$t" '"blend.channel=a"'
if printf '%s' "$t" | grep -q early_ray_termination; then echo "FAIL: mip has no termination"; fails=$((fails + 1)); fi
err=$("$PY" "$B" --translate bonsai phong 2>&1) && { echo "FAIL: unknown mode accepted"; fails=$((fails + 1)); }
check "unknown mode refused by name" "$err" "unknown mode 'phong'"
t=$("$PY" "$B" --translate engine shaded --size 256)
check "a scene without shading gets lights" "$t" 'shading.lights=\[\{direction: \[-0.4, 0.5, 1.0\]'
# vpsim accepts every override the translation makes.
mapfile -t ov < <(printf '%s' "$t" | python3 -c "import json, sys; print('\n'.join(json.load(sys.stdin)['vpsim_overrides']))")
args=()
for o in "${ov[@]}"; do args+=(-p "$o"); done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
if (cd "$ROOT" && "$VPSIM" render testbench/regress/engine/scene.yaml --mode functional --threads 1 -q --no-png -o "$out/e.exr" "${args[@]}") > "$out/log" 2>&1; then
  echo "ok:   vpsim renders the translated engine shaded scene"
else
  echo "FAIL: vpsim refused the translated scene:"; cat "$out/log"; fails=$((fails + 1))
fi
[ "$fails" -eq 0 ]
