#!/usr/bin/env bash
# Rewrites the expected digests of the bit-true regression set (testbench/regress_bittrue/).
#
# Usage: scripts/update_bittrue_digests.sh [BUILD_DIR] [CASE ...]
#   BUILD_DIR defaults to build (the vpsim binary must be built there); with no CASE every
#   case directory is updated. Each case is rendered with
#     vpsim render CASE/scene.yaml --mode functional [-d name=value per line of CASE/datapath]
#   and the digest it prints is written to CASE/expected_digest. Run this only when a change
#   to the datapath output is intended, and say why in the commit message: the
#   functional_regress_test fails on any digest change until then.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
shift $(( $# > 0 ? 1 : 0 ))
vpsim="$build/vpsim"
[ -x "$vpsim" ] || { echo "no $vpsim: build the vpsim target first" >&2; exit 2; }
set_dir="$root/testbench/regress_bittrue"
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
  for d in "$set_dir"/*/; do cases+=("$(basename "$d")"); done
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cd "$root"
for c in "${cases[@]}"; do
  dir="$set_dir/$c"
  [ -f "$dir/scene.yaml" ] || { echo "no case $c ($dir/scene.yaml)" >&2; exit 2; }
  args=()
  if [ -f "$dir/datapath" ]; then
    while read -r line; do [ -n "$line" ] && args+=(-d "$line"); done < "$dir/datapath"
  fi
  digest="$("$vpsim" render "$dir/scene.yaml" --mode functional --no-png -o "$out/$c.exr" \
            "${args[@]}" | sed -n 's/^digest \([0-9a-f]\{16\}\)$/\1/p')"
  [ -n "$digest" ] || { echo "$c: no digest printed" >&2; exit 1; }
  old="$(cat "$dir/expected_digest" 2>/dev/null || echo none)"
  echo "$digest" > "$dir/expected_digest"
  if [ "$old" = "$digest" ]; then echo "$c: $digest (unchanged)"; else echo "$c: $old -> $digest"; fi
done
