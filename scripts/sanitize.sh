#!/usr/bin/env bash
# sanitize.sh [--input-layer] [CTEST ARGS...]
# Builds vpsim with AddressSanitizer + UndefinedBehaviorSanitizer (GCC, -O1) in ./build-asan and
# runs the test suite there; any sanitizer report aborts the test that triggered it
# (halt_on_error, no recovery), so it fails.
#   (no option)     everything is built and the whole suite runs (not the heavy label: the
#                   Release build runs that). About 40 CPU minutes on this 2-core machine.
#   --input-layer   only the input layer: the tests labelled "input" (volume readers, scene
#                   files, images, params, memory configuration refusals, the fuzz harnesses'
#                   replays of their seeds and crashers) and what they link (.ci/run runs these in the clang
#                   fuzz tree instead: scripts/fuzz.sh --input-tests).
set -euo pipefail
cd "$(dirname "$0")/.."
targets=()
ctest_args=()
if [ "${1:-}" = "--input-layer" ]; then
  shift
  targets=(input_layer_tests)  # testbench/tests/CMakeLists.txt lists them
  ctest_args=(-L input)
fi
if [ ! -f build-asan/build.ninja ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g -fno-omit-frame-pointer" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all"
fi
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build build-asan --parallel "$(nproc)" --target "${targets[@]}"
else
  cmake --build build-asan --parallel "$(nproc)"
fi
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" "${ctest_args[@]}" "$@"
