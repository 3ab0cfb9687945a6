#!/usr/bin/env bash
# Profile-guided build of vpsim (docs/performance.md, "Profile-guided build").
#
#   bash scripts/build_pgo.sh [BUILD_DIR]      # default: build-pgo
#
# Three steps in BUILD_DIR: an instrumented vpsim (-DVPSIM_PGO=generate), training runs that
# write its profile, and vpsim built again from the profile (-DVPSIM_PGO=use). The training
# runs render the regression scenes of testbench/regress other than the four benchmark scenes
# (scripts/bench.py), in the golden, functional and cycle modes, one thread each, so the
# benchmark scenes measure the build on scenes it was not trained on. Needs the set-up of
# scripts/setup.sh (packages) and the volumes of ../shared/data. Only vpsim is built; the
# result simulates exactly what the normal build does (check it with scripts/identity_check.py
# and the digests `vpsim render` prints).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build-pgo}
BENCH_SCENES=$(python3 -c 'import sys; sys.path.insert(0, "scripts"); import bench; print(" ".join(bench.DEFAULT_SCENES))')
SCENES=()
for dir in testbench/regress/*/; do
  name=$(basename "$dir")
  [[ " $BENCH_SCENES " == *" $name "* ]] && continue
  SCENES+=("${dir%/}/scene.yaml")
done
[ ${#SCENES[@]} -gt 0 ] || { echo "build_pgo: no training scenes under testbench/regress" >&2; exit 1; }

echo "build_pgo: instrumented build in $BUILD"
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DVPSIM_PGO=generate >/dev/null
cmake --build "$BUILD" --parallel "$(nproc)" --target vpsim
find "$BUILD" -name '*.gcda' -delete  # a profile from an earlier training run would add up

echo "build_pgo: training on ${#SCENES[@]} scenes (not the benchmark scenes: $BENCH_SCENES)"
for scene in "${SCENES[@]}"; do
  for mode in golden functional cycle; do
    threads=(--threads 1)
    [ "$mode" = cycle ] && threads=()  # the cycle tier is one thread
    if ! "$BUILD/vpsim" render "$scene" --mode "$mode" "${threads[@]}" -q --no-png >/dev/null; then
      echo "build_pgo: training run failed: vpsim render $scene --mode $mode" >&2
      exit 1
    fi
  done
done
profiles=$(find "$BUILD" -name '*.gcda' | wc -l)
[ "$profiles" -gt 0 ] || { echo "build_pgo: the training runs wrote no profile" >&2; exit 1; }

echo "build_pgo: optimised build from $profiles profile files"
cmake -S . -B "$BUILD" -DVPSIM_PGO=use >/dev/null
cmake --build "$BUILD" --parallel "$(nproc)" --target vpsim
echo "build_pgo: $BUILD/vpsim (compare: python3 scripts/bench.py --modes cycle --vpsim $BUILD/vpsim --against build/vpsim)"
