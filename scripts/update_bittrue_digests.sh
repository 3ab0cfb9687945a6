#!/usr/bin/env bash
# Rewrites the expected digests of the bit-true regression set (testbench/regress_bittrue/),
# refusing any case whose render misses its budget against the golden.
#
# Usage: scripts/update_bittrue_digests.sh [BUILD_DIR] [CASE ...]
#   BUILD_DIR defaults to build (the vpsim binary must be built there); with no CASE every
#   case directory is updated. Each case is rendered with
#     vpsim render CASE/scene.yaml --mode functional --reference golden
#           [-d name=value per line of CASE/datapath]
#   which prints the digest and the error against the golden (RMSE and max |d| in LSB of the
#   output format, as functional_regress_test computes them). Every case is rendered and
#   checked against its CASE/budget (max_lsb:, rmse:) first; if any misses its budget, the
#   script names the case, the figure and the budget, exits 1 and writes no digest at all.
#   Otherwise it prints the figures of every case and writes each digest to
#   CASE/expected_digest. Run this only when a change to the datapath output is intended, and
#   say why in the commit message: the functional_regress_test fails on any digest change
#   until then.
#
#   The figures are compared as vpsim prints them (RMSE to 4 decimals, max |d| to 3), with the
#   rounding counted against the case: a figure passes when printed + half a unit of its last
#   digit is within the budget, so no figure above its budget passes (functional_regress_test
#   compares the unrounded figures).
#
#   VPSIM_BITTRUE_DIR: the set's folder (default testbench/regress_bittrue), for tests that
#   run the script on copies of cases.
# Exit status: 0 digests written, 1 a case missed its budget or printed no figures (nothing
# written), 2 usage or set-up errors.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
shift $(( $# > 0 ? 1 : 0 ))
vpsim="$build/vpsim"
[ -x "$vpsim" ] || { echo "no $vpsim: build the vpsim target first" >&2; exit 2; }
set_dir="${VPSIM_BITTRUE_DIR:-$root/testbench/regress_bittrue}"
[ -d "$set_dir" ] || { echo "no bit-true set folder $set_dir" >&2; exit 2; }
set_dir="$(cd "$set_dir" && pwd)"
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
  for d in "$set_dir"/*/; do [ -f "$d/scene.yaml" ] && cases+=("$(basename "$d")"); done
fi
[ ${#cases[@]} -gt 0 ] || { echo "no cases in $set_dir" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cd "$root"

# budget_of FILE KEY: the number after "KEY:" (empty when absent).
budget_of() { sed -n "s/^$2:[[:space:]]*\([-+0-9.eE]*\).*/\1/p" "$1" | head -n 1; }
# within PRINTED HALF_UNIT BUDGET: exit 0 when printed + half_unit <= budget.
within() { awk -v p="$1" -v h="$2" -v b="$3" 'BEGIN { exit !(p + h <= b) }'; }

refused=0
digests=()
for c in "${cases[@]}"; do
  dir="$set_dir/$c"
  [ -f "$dir/scene.yaml" ] || { echo "no case $c ($dir/scene.yaml)" >&2; exit 2; }
  [ -f "$dir/budget" ] || { echo "$c: no budget file ($dir/budget)" >&2; exit 2; }
  max_budget="$(budget_of "$dir/budget" max_lsb)"
  rmse_budget="$(budget_of "$dir/budget" rmse)"
  [ -n "$max_budget" ] && [ -n "$rmse_budget" ] ||
    { echo "$c: $dir/budget needs max_lsb: and rmse:" >&2; exit 2; }
  args=()
  if [ -f "$dir/datapath" ]; then
    while read -r line; do [ -n "$line" ] && args+=(-d "$line"); done < "$dir/datapath"
  fi
  log="$out/$c.log"
  if ! "$vpsim" render "$dir/scene.yaml" --mode functional --reference golden --no-png \
       -o "$out/$c.exr" --error-image "$out/$c-error.png" "${args[@]}" > "$log" 2>&1; then
    cat "$log" >&2
    echo "$c: the render failed; no digest written" >&2
    exit 1
  fi
  digest="$(sed -n 's/^digest \([0-9a-f]\{16\}\)$/\1/p' "$log")"
  err="$(grep '^error vs golden: ' "$log" || true)"
  rmse="$(sed -n 's/.* RMSE \([0-9.]*\) LSB.*/\1/p' <<< "$err")"
  maxd="$(sed -n 's/.* max |d| \([0-9.]*\) LSB.*/\1/p' <<< "$err")"
  if [ -z "$digest" ] || [ -z "$rmse" ] || [ -z "$maxd" ]; then
    cat "$log" >&2
    echo "$c: no digest or error figures printed; no digest written" >&2
    exit 1
  fi
  ok=1
  if ! within "$rmse" 0.00005 "$rmse_budget"; then
    echo "$c: RMSE $rmse LSB against the golden misses its budget rmse: $rmse_budget ($dir/budget)" >&2
    ok=0
  fi
  if ! within "$maxd" 0.0005 "$max_budget"; then
    echo "$c: max |d| $maxd LSB against the golden misses its budget max_lsb: $max_budget ($dir/budget)" >&2
    ok=0
  fi
  if [ $ok = 1 ]; then
    echo "$c: RMSE $rmse LSB (budget $rmse_budget), max |d| $maxd LSB (budget $max_budget): within budget"
  else
    refused=1
  fi
  digests+=("$digest")
done

if [ $refused = 1 ]; then
  echo "refused: a case missed its budget against the golden; no digest written" >&2
  exit 1
fi
for i in "${!cases[@]}"; do
  c="${cases[$i]}"
  digest="${digests[$i]}"
  dir="$set_dir/$c"
  old="$(cat "$dir/expected_digest" 2>/dev/null || echo none)"
  echo "$digest" > "$dir/expected_digest"
  if [ "$old" = "$digest" ]; then echo "$c: $digest (unchanged)"; else echo "$c: $old -> $digest"; fi
done
