#!/usr/bin/env bash
# scripts/update_bittrue_digests.sh on copies of two procedural cases of the bit-true set
# (no data files needed): a case whose budget it misses is refused, naming the case, the
# figure and the budget, and no digest is written (neither its own nor another case's of the
# same run); within budget it prints the figures and writes the digest.
# Usage: update_digests_test.sh <build dir> <project root>
set -u
BUILD=$1
ROOT=$2
SCRIPT="$ROOT/scripts/update_bittrue_digests.sh"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
fails=0
passes=0
check() {  # check "description" expected actual
  if [ "$2" != "$3" ]; then echo "FAIL: $1 (got '$3', expected '$2')"; fails=$((fails + 1));
  else echo "ok:   $1"; passes=$((passes + 1)); fi
}
contains() {  # contains FILE TEXT -> 0 when found
  grep -qF -- "$2" "$1"; echo $?
}

SET="$WORK/set"
mkdir -p "$SET"
for c in phantom16_minip_crop phantom_multifield_modulation; do
  cp -r "$ROOT/testbench/regress_bittrue/$c" "$SET/$c"
done
good=$(cat "$SET/phantom16_minip_crop/expected_digest")

# 1. A budget far below what the datapath reaches: refused, nothing written.
printf 'max_lsb: 0.001\nrmse: 0.0001\n' > "$SET/phantom16_minip_crop/budget"
echo "0123456789abcdef" > "$SET/phantom_multifield_modulation/expected_digest"
cp -r "$SET" "$WORK/before"
VPSIM_BITTRUE_DIR="$SET" bash "$SCRIPT" "$BUILD" > "$WORK/out1" 2> "$WORK/err1"
check "a missed budget exits 1" 1 $?
cat "$WORK/err1"
check "the refusal names the case and the RMSE against its budget" 0 \
  "$(contains "$WORK/err1" "phantom16_minip_crop: RMSE ")"
check "the refusal names the budget" 0 "$(contains "$WORK/err1" "misses its budget rmse: 0.0001")"
check "the refusal names the max |d| against its budget" 0 \
  "$(contains "$WORK/err1" "misses its budget max_lsb: 0.001")"
check "the refusal says nothing was written" 0 "$(contains "$WORK/err1" "no digest written")"
diff -r "$WORK/before" "$SET" > /dev/null
check "nothing is written: the set is unchanged, the other case's digest too" 0 $?
check "the case within its budget is reported" 0 \
  "$(contains "$WORK/out1" "phantom_multifield_modulation: RMSE ")"

# 2. Only the broken case: refused, its digest untouched.
VPSIM_BITTRUE_DIR="$SET" bash "$SCRIPT" "$BUILD" phantom16_minip_crop > /dev/null 2> "$WORK/err2"
check "one named case that misses its budget exits 1" 1 $?
check "its digest is untouched" "$good" "$(cat "$SET/phantom16_minip_crop/expected_digest")"

# 3. The budgets restored: the figures are printed and the digests written.
cp "$ROOT/testbench/regress_bittrue/phantom16_minip_crop/budget" "$SET/phantom16_minip_crop/budget"
echo "0000000000000000" > "$SET/phantom16_minip_crop/expected_digest"
VPSIM_BITTRUE_DIR="$SET" bash "$SCRIPT" "$BUILD" > "$WORK/out3" 2> "$WORK/err3"
check "within budget exits 0" 0 $?
cat "$WORK/out3"
grep -Eq "^phantom16_minip_crop: RMSE [0-9.]+ LSB \(budget 0.2\), max \|d\| [0-9.]+ LSB \(budget 5\): within budget$" "$WORK/out3"
check "the figures and budgets are printed per case" 0 $?
check "the digest is written (the checked-in one)" "$good" \
  "$(cat "$SET/phantom16_minip_crop/expected_digest")"
check "the other case's digest is rewritten" \
  "$(cat "$ROOT/testbench/regress_bittrue/phantom_multifield_modulation/expected_digest")" \
  "$(cat "$SET/phantom_multifield_modulation/expected_digest")"

# 4. A set folder without the case, and a budget file without a key: set-up errors (exit 2).
VPSIM_BITTRUE_DIR="$SET" bash "$SCRIPT" "$BUILD" no_such_case > /dev/null 2>&1
check "an unknown case exits 2" 2 $?
printf 'rmse: 0.2\n' > "$SET/phantom16_minip_crop/budget"
VPSIM_BITTRUE_DIR="$SET" bash "$SCRIPT" "$BUILD" phantom16_minip_crop > /dev/null 2>&1
check "a budget without max_lsb exits 2" 2 $?

echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
