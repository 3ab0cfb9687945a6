#!/usr/bin/env bash
# Functional bit-true renderer speed: aneurism 256^3 -> 512^2, oblique, shaded (the benchmark
# scene testbench/regress/aneurism/scene.yaml), single thread, release build. Runs the render
# five times and prints each run's simulated samples per host second (wall clock, the
# end-of-run line) and per CPU second (immune to other load on the machine), and the medians.
#
# Usage: scripts/bench_functional.sh [BUILD_DIR] [SCENE] [extra vpsim render args...]
#   BUILD_DIR defaults to build; the vpsim binary must exist there (cmake --build BUILD_DIR
#   --target vpsim). Host time is the render's own (volume loading excluded).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
scene="${2:-$root/testbench/regress/aneurism/scene.yaml}"
shift $(( $# > 2 ? 2 : $# ))
vpsim="$build/vpsim"
[ -x "$vpsim" ] || { echo "no $vpsim: build the vpsim target first" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cd "$root"
rates=()
cpu_rates=()
for i in 1 2 3 4 5; do
  text="$("$vpsim" render "$scene" --mode functional --no-png -o "$out/bench.exr" "$@")"
  line="$(tail -1 <<<"$text")"
  rate="$(sed -E 's/.*, ([0-9.e+]+) samples\/s.*/\1/' <<<"$line")"
  samples="$(sed -E 's/.*samples ([0-9]+),.*/\1/' <<<"$line")"
  cpu_rate="$(sed -n -E 's/^functional host time .*\(([0-9.e+]+) samples per CPU second\)$/\1/p' <<<"$text")"
  echo "run $i: $samples samples, $rate samples/s (wall), $cpu_rate samples per CPU second"
  rates+=("$rate")
  cpu_rates+=("$cpu_rate")
done
median="$(printf '%s\n' "${rates[@]}" | sort -g | sed -n 3p)"
cpu_median="$(printf '%s\n' "${cpu_rates[@]}" | sort -g | sed -n 3p)"
echo "functional median of 5: $median samples/s wall, $cpu_median samples per CPU second (target 5e7, stretch 1e8)"
