#!/usr/bin/env bash
# End-to-end checks of the vpsim executable: default run, render, compare exit codes, errors.
# Usage: cli_smoke.sh <vpsim binary> <project root>
set -u
VPSIM=$1
ROOT=$2
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
fails=0
passes=0
check() {  # check "description" expected_rc actual_rc
  if [ "$2" != "$3" ]; then echo "FAIL: $1 (exit $3, expected $2)"; fails=$((fails + 1));
  else echo "ok:   $1"; passes=$((passes + 1)); fi
}

"$VPSIM" > default.log 2>&1; check "default run succeeds" 0 $?
[ -s vpsim-default.exr ] && [ -s vpsim-default.png ]; check "default run writes EXR and PNG" 0 $?
[ -s vpsim-default.stats.json ]; check "default run writes the counters as JSON" 0 $?
grep -q "^cycle model: " default.log; check "default run is the cycle-accurate chip" 0 $?
grep -q "unit (cycles)" default.log; check "default run prints the counter report" 0 $?
grep -q "^error vs golden: MAE" default.log; check "default run prints the error against the golden" 0 $?
grep -q "^vpsim: cycles [0-9]*, samples [0-9]*, host .* samples per CPU second" default.log
check "default run ends with the end-of-run line" 0 $?

cat > s.yaml <<'YAML'
volume: {phantom: {kind: sphere, size: [24, 24, 24]}}
camera: {image: [48, 48], azimuth: 20, elevation: 10}
classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 0.8]]}}
YAML
"$VPSIM" render s.yaml -o g.exr -q > /dev/null; check "render golden" 0 $?
"$VPSIM" render s.yaml --mode raycast -o r.exr -q > /dev/null; check "render raycast" 0 $?
"$VPSIM" compare g.exr g.exr > same.log; check "compare identical images exits 0" 0 $?
grep -q "inf" same.log; check "identical images report PSNR inf" 0 $?
"$VPSIM" render s.yaml -p blend.mode=mip -o m.exr -q > /dev/null; check "render with override" 0 $?
"$VPSIM" render s.yaml -o out.png -q 2> png.log; check "-o must name an EXR" 2 $?
grep -q "BadOption.*out.png" png.log; check "-o refusal names the file" 0 $?
"$VPSIM" compare g.exr m.exr --tolerance 0 > diff.log; check "compare different images exits 1" 1 $?
[ -s g-vs-m-error.png ]; check "compare writes an error image" 0 $?
"$VPSIM" compare g.exr r.exr --tolerance 1e-6 > gr.log; check "golden and raycast agree to 1e-6 in the EXR" 0 $?

echo "blend: {mode: mip, colour: red}" >> s.yaml
"$VPSIM" render s.yaml -q 2> err.log; check "unknown key exits 2" 2 $?
grep -q "UnknownKey.*blend.colour.*line 4" err.log; check "unknown key is named with its line" 0 $?
"$VPSIM" render nonexistent.yaml 2> /dev/null; check "missing scene exits 2" 2 $?
"$VPSIM" info "$ROOT/CMakeLists.txt" 2> info.log; check "info on a non-volume exits 2" 2 $?

# info --scene describes a headerless raw volume from its scene entry (and a phantom).
printf '\x00\x01\x02\x03\x04\x05\x06\xff' > tiny.raw
cat > raw.yaml <<'YAML'
volume:
  raw: {files: [tiny.raw], dims: [2, 2, 2], type: uint8, spacing: [0.5, 0.5, 2]}
fields: [{position: 0, bits: 8}]
camera: {image: [8, 8]}
YAML
"$VPSIM" info --scene raw.yaml > rinfo.log 2> rinfo.err; check "info --scene on a raw volume" 0 $?
grep -q "^dims: *2 x 2 x 2 (8 voxels)" rinfo.log; check "info --scene prints the raw dims" 0 $?
grep -q "^native type: *uint8" rinfo.log; check "info --scene prints the raw type" 0 $?
grep -q "^native range: *0 \.\. 255" rinfo.log; check "info --scene prints the value range" 0 $?
grep -q "^spacing: *0.5 x 0.5 x 2 mm" rinfo.log; check "info --scene prints the spacing" 0 $?
grep -q "^mapping: " rinfo.log; check "info --scene prints the code mapping" 0 $?
grep -q "^scene: *raw.yaml (volume.raw)" rinfo.log; check "info --scene names the source key" 0 $?
grep -q "^fields: *0: bits 0..7 (8 bits), unsigned_fraction$" rinfo.log
check "info --scene prints the fields" 0 $?
"$VPSIM" info --scene raw.yaml -p volume.raw.type=int8 > rinfo2.log 2>&1
grep -q "^native range: *-1 \.\. 6" rinfo2.log; check "info --scene applies -p overrides" 0 $?
"$VPSIM" info --scene s.yaml > pinfo.log 2>&1; check "info --scene on a phantom" 0 $?
grep -q "^scene: *s.yaml (volume.phantom)" pinfo.log && grep -q "the default: one field" pinfo.log
check "info --scene on a phantom names it and the default field" 0 $?
"$VPSIM" render "$ROOT/testbench/regress/neghip/scene.yaml" --mode cycle -q > cyc.log 2> /dev/null
check "cycle mode runs" 0 $?
grep -q "^vpsim: cycles [0-9]" cyc.log; check "cycle mode ends with simulated cycles" 0 $?
"$VPSIM" render "$ROOT/testbench/regress/neghip/scene.yaml" --stats st.json -q 2> st.log
check "--stats outside cycle mode exits 2" 2 $?
grep -q "ModeUnavailable.*--stats" st.log; check "--stats refusal names the option" 0 $?
"$VPSIM" render "$ROOT/testbench/regress/neghip/scene.yaml" --mode cycle --vcd-window 0:10 -q 2> vw.log
check "--vcd-window without --vcd exits 2" 2 $?
"$VPSIM" render "$ROOT/testbench/regress/neghip/scene.yaml" --mode cycle --hw pipelinez=2 -q 2> hw.log
check "unknown hardware key exits 2" 2 $?
grep -q "pipelinez" hw.log; check "unknown hardware key is named" 0 $?

echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
