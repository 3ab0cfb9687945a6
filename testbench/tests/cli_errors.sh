#!/usr/bin/env bash
# Every refusal of the vpsim executable is one line "vpsim: error [Code]: message" on stderr
# and exit status 2, within seconds: CLI parse errors, bad option values, scene values out of
# range, overrides, binary input, refresh-starved memory. Inputs are made here.
# Usage: cli_errors.sh <vpsim binary> <project root>
set -u
VPSIM=$1
ROOT=$2
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
fails=0
passes=0
# expect "description" Code 'message regex' command...: exit 2 within 60 s, the last stderr
# line is "vpsim: error [Code]: ..." matching the regex, and stderr holds no raw control bytes.
expect() {
  local what=$1 code=$2 re=$3
  shift 3
  timeout 60 "$@" > out.log 2> err.log
  local rc=$?
  local line
  line=$(grep -a "^vpsim: error \[" err.log | tail -n 1)
  if [ "$rc" != 2 ]; then
    echo "FAIL: $what (exit $rc, expected 2)"; sed -n 1,5p err.log; fails=$((fails + 1)); return
  fi
  if ! printf '%s\n' "$line" | grep -Eq "^vpsim: error \[$code\]: .*$re"; then
    echo "FAIL: $what: '$line' does not match [$code] /$re/"; fails=$((fails + 1)); return
  fi
  if LC_ALL=C grep -q $'[\x01-\x08\x0b-\x1f\x7f]' err.log; then
    echo "FAIL: $what: stderr holds raw control bytes"; fails=$((fails + 1)); return
  fi
  echo "ok:   $what"; passes=$((passes + 1))
}

cat > s.yaml <<'YAML'
volume: {phantom: {kind: sphere, size: [16, 16, 16]}}
camera: {image: [24, 24], azimuth: 20}
classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 0.8]]}}
YAML

# CLI parse errors: code Usage, CLI11's text and a hint to --help.
expect "unknown option" Usage "--bogus.*vpsim render --help" "$VPSIM" render s.yaml --bogus
expect "missing positional" Usage "scene.*vpsim render --help" "$VPSIM" render
expect "unknown subcommand" Usage "frobnicate.*vpsim --help" "$VPSIM" frobnicate
expect "option needs a value" Usage "--tolerance" "$VPSIM" compare a.exr b.exr --tolerance
expect "mode not allowed" Usage "--mode" "$VPSIM" render s.yaml --mode quantum
expect "repeats out of range" Usage "--repeats" "$VPSIM" mem-bench --repeats 0
"$VPSIM" --help > help.log 2>&1; rc=$?
if [ "$rc" = 0 ] && grep -q "Usage" help.log; then echo "ok:   --help exits 0"; passes=$((passes + 1));
else echo "FAIL: --help (exit $rc)"; fails=$((fails + 1)); fi

expect "option number overflowing its type" Usage "--float-bits = 99999999999.*out of range" \
  "$VPSIM" info nothing.nrrd --float-bits 99999999999

# compare: negative tolerance, threshold and gain are BadValue (before any file is read).
expect "negative tolerance" BadValue "--tolerance -1 must be" "$VPSIM" compare a.exr b.exr --tolerance -1
expect "negative pixel threshold" BadValue "--pixel-threshold" "$VPSIM" compare a.exr b.exr --pixel-threshold -0.5
expect "negative gain" BadValue "--gain -2" "$VPSIM" compare a.exr b.exr --gain -2

# info --scene: exactly one of a path and --scene; a scene without a volume; --float-bits.
expect "info with neither a path nor --scene" Usage "exactly one" "$VPSIM" info
expect "info with a path and --scene" Usage "exactly one" "$VPSIM" info x.nrrd --scene s.yaml
printf 'camera: {image: [8, 8]}\n' > novol.yaml
expect "info --scene of a scene without a volume" MissingKey "novol.yaml: the scene has no 'volume' section" \
  "$VPSIM" info --scene novol.yaml
expect "info --scene with --float-bits" BadOption "--float-bits applies to a volume file" \
  "$VPSIM" info --scene s.yaml --float-bits 12
printf "volume: {raw: {pattern: 'none.{}', first: 1, last: 1, dims: [4, 4, 4], type: uint8}}\n" > rawmiss.yaml
expect "info --scene with a raw file missing" FileNotFound "volume.raw.pattern file" \
  "$VPSIM" info --scene rawmiss.yaml
# (a scene named without a folder has the working directory as its base; it was an
# [Internal] "cannot make absolute path" before)
expect "render of a scene named without a folder, a file missing" FileNotFound "volume.raw.pattern file" \
  "$VPSIM" render rawmiss.yaml
expect "info -p without --scene" BadOption "-p volume.raw.type=uint8: overrides apply to a scene" \
  "$VPSIM" info x.nrrd -p volume.raw.type=uint8
expect "info --scene: a typo in the volume section" UnknownKey "volume.phantom.sise" \
  "$VPSIM" info --scene s.yaml -p volume.phantom.sise=3

# A key an override created is named by the override, never by "line 0".
expect "override creating look_at beside azimuth" ConflictingKeys \
  "-p camera.look_at.center=\[0,0,0\]: 'camera.look_at': use either" \
  "$VPSIM" render s.yaml -q -p "camera.look_at.center=[0,0,0]"
if grep -q "line 0" err.log; then echo "FAIL: the message says line 0"; fails=$((fails + 1));
else echo "ok:   no line 0"; passes=$((passes + 1)); fi
expect "override adding a second volume source" BadValue \
  "-p volume.raw.dims=\[4,4,4\]: 'volume' needs exactly one of" \
  "$VPSIM" render s.yaml -q -p "volume.raw.dims=[4,4,4]"

# Scene values: overflow, non-integers, overrides named, physical ranges.
expect "image overflowing its type" BadValue "-p camera.image=\[99999999999,1\].*99999999999 is outside the range 1\.\.16384" \
  "$VPSIM" render s.yaml -q -p "camera.image=[99999999999,1]"
expect "override named, not the file line" BadValue "-p camera.azimuth=abc: 'camera.azimuth' must be a number" \
  "$VPSIM" render s.yaml -q -p camera.azimuth=abc
{ cat s.yaml; echo "shading: {lights: [{intensity: -5}]}"; } > light.yaml
expect "negative light intensity" BadValue "light.yaml: 'shading.lights\[0\].intensity' \(line 4\) = -5 is outside the range \[0, 15\].*non-negative" \
  "$VPSIM" render light.yaml -q
expect "huge specular colour" BadValue "specular_color.*1e\+300 is outside the range \[0, 1\]" \
  "$VPSIM" render s.yaml -q -p "shading.material.specular_color=[1e300,0,0]"
expect "non-integer phantom size" BadValue "volume.phantom.size.*must be an integer, got 5.9" \
  "$VPSIM" render s.yaml -q -p "volume.phantom.size=[5.9,4.2,6.99]"
expect "phantom too large for memory" TooLarge "needs at least [0-9]+ bytes" \
  "$VPSIM" render s.yaml -q -p "volume.phantom.size=[65536,65536,65536]"
# --max-memory sets the limit the estimate is held to (before or after the subcommand): s.yaml's
# 16^3 phantom with a 256^2 image needs 2 x 16^3 + 2 x 40 x 256^2 = 5251072 bytes.
expect "scene over --max-memory" TooLarge "needs at least 5251072 bytes.*limit of 1048576 bytes" \
  "$VPSIM" render s.yaml -q --max-memory 1M -p "camera.image=[256,256]"
expect "--max-memory before the subcommand" TooLarge "limit of 1048576 bytes" \
  "$VPSIM" --max-memory 1024K render s.yaml -q -p "volume.phantom.size=[128,128,128]"
# The tier's own buffers count too: s.yaml at 256^2 passes the scene's estimate (5 251 072 bytes)
# under 6 MiB, but the chip's accumulators, codes, board memory and the golden reference do not.
expect "tier buffers over --max-memory" TooLarge "--mode cycle needs about [0-9]+ bytes.*board memory.*golden reference.*limit of 6291456" \
  "$VPSIM" render s.yaml -q --max-memory 6M -m cycle --reference golden -p "camera.image=[256,256]"
expect "--max-memory not a size" BadValue "--max-memory '12Q' is not a positive size" \
  "$VPSIM" render s.yaml -q --max-memory 12Q
expect "--max-memory zero" BadValue "--max-memory '0' is not a positive size" \
  "$VPSIM" render s.yaml -q --max-memory 0

# Binary bytes in a scene are escaped, not printed.
printf 'name: \x01\x02\xff\xfe\n' > bin.yaml
cat s.yaml >> bin.yaml
printf 'z_sampling: "\x07\x1b[31m\xc3"\n' >> bin.yaml
expect "binary scalar is escaped" BadValue 'z_sampling.*\\x07\\x1b\[31m\\xc3' "$VPSIM" render bin.yaml -q

# Refresh-starved memory is refused up front, naming the bound.
expect "mem-bench with tRFC 100000" BadTiming "tREFI = 1040 clocks.*at least .* = 100011 clocks" \
  "$VPSIM" mem-bench --repeats 1 --param memory.timing.tRFC=100000
expect "render with tREFI 1" BadTiming "tREFI = 1 clocks" \
  "$VPSIM" render s.yaml --mode cycle -q --hw memory.timing.tREFI=1
expect "render with tREFI 0" BadTiming "tREFI = 0 clocks" \
  "$VPSIM" render s.yaml --mode cycle -q --hw memory.timing.tREFI=0

expect "hardware key overflowing its type" ParamOutOfRange "--hw pipelines=99999999999: .*out of range for its type" \
  "$VPSIM" render s.yaml --mode cycle -q --hw pipelines=99999999999
expect "deadlock_limit below its floor" BadParam "deadlock_limit = 10 is below 182 steps" \
  "$VPSIM" render s.yaml --mode cycle -q --hw deadlock_limit=10

# Request-trace options (docs/memory.md, "Replaying traces in DRAMsim3 and Ramulator 2").
expect "trace map unknown" BadOption "--mem-trace-map xor: expected physical or linear" \
  "$VPSIM" render s.yaml --mode cycle -q --no-png --mem-trace t.trace --mem-trace-map xor
expect "trace format unknown" BadOption "--mem-trace-format dramsim2: expected dramsim3 or ramulator2" \
  "$VPSIM" render s.yaml --mode cycle -q --no-png --mem-trace t.trace --mem-trace-format dramsim2
expect "trace options without a trace" BadOption "need --mem-trace FILE" \
  "$VPSIM" render s.yaml --mode cycle -q --no-png --mem-trace-map linear
expect "linear trace on 12 channels" BadOption "12 channels is not a power of two" \
  "$VPSIM" render s.yaml --mode cycle -q --no-png --mem-trace t.trace --mem-trace-map linear --hw memory.channels=12
expect "trace format outside cycle mode" ModeUnavailable "--mem-trace-format: this option applies to --mode cycle" \
  "$VPSIM" render s.yaml --mode golden -q --no-png --mem-trace-format ramulator2
# Thread counts (golden, raycast, functional) and the tier-specific render switches.
expect "render with --threads 0" BadThreads "--threads 0: the thread count must be at least 1" \
  "$VPSIM" render s.yaml --mode functional -q --no-png --threads 0
expect "render with --threads -2" BadThreads "--threads -2: the thread count must be at least 1" \
  "$VPSIM" render s.yaml --mode golden -q --no-png --threads -2
expect "--threads in cycle mode" ModeUnavailable "--threads applies to --mode golden, raycast and functional" \
  "$VPSIM" render s.yaml --mode cycle -q --no-png --threads 2
expect "--no-skip outside functional" ModeUnavailable "--no-skip applies to --mode functional only" \
  "$VPSIM" render s.yaml --mode golden -q --no-png --no-skip

# TIFF and .npy refusals through `vpsim info`.
printf 'not a tiff' > bad.tif
expect "info on a file that is not TIFF" MalformedFile "bad.tif: not a TIFF file" "$VPSIM" info bad.tif
python3 -c "
h = \"{'descr': '|O', 'fortran_order': False, 'shape': (1, 1, 1), }\"
h += ' ' * (63 - 10 - len(h)) + '\\n'
open('obj.npy', 'wb').write(b'\\x93NUMPY\\x01\\x00' + bytes([len(h), 0]) + h.encode() + bytes(8))"
expect "info on an object array" UnsupportedType "obj.npy: .npy dtype '\\|O' \\(object arrays" "$VPSIM" info obj.npy

# The command stream and the USB link (docs/command-stream.md). No board on the test machine:
# the USB commands are checked up to enumeration.
echo "(no USB prototype board is expected on this machine: the USB commands must say so)"
expect "board list with no board" NoBoard "no USB device with VID:PID 1209:0001 found" "$VPSIM" board list
expect "render on a board that is not there" NoBoard "no USB device with VID:PID abcd:0002 found" \
  "$VPSIM" render s.yaml --mode cycle -q --board usb:1-1 --vid 0xabcd --pid 2
expect "a board spec that is not usb" BadOption "--board pci: expected usb or usb:BUS-PORT" \
  "$VPSIM" render s.yaml --mode cycle -q --board pci
expect "a USB id that is not hex" BadOption "--vid 12345: a USB id is 4 hexadecimal digits" "$VPSIM" board list --vid 12345
expect "--record outside the cycle mode" ModeUnavailable "--record: this option applies to --mode cycle" \
  "$VPSIM" render s.yaml --mode functional -q --record x.vpcs
printf 'VPCS' > short.vpcs
expect "replay of a truncated stream" Truncated "short.vpcs: the stream ends 4 bytes into a packet" \
  "$VPSIM" replay short.vpcs -q
expect "replay of a missing stream" NotFound "cannot open the stream file nothere.vpcs" \
  "$VPSIM" replay nothere.vpcs -q
expect "replay with a scene (the stream carries everything)" Usage "were not expected" \
  "$VPSIM" replay short.vpcs --scene s.yaml -q

echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
