#!/usr/bin/env bash
# Builds vpsim with AddressSanitizer + UndefinedBehaviorSanitizer (GCC, -O1) in ./build-asan and
# runs the whole test suite there (the heavy label is left to the Release build: same code,
# its scenes are the regression scenes the suite already renders smaller). Any sanitizer
# report aborts the test that triggered it (halt_on_error, no recovery), so it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build-asan/build.ninja ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g -fno-omit-frame-pointer" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all"
fi
cmake --build build-asan --parallel "$(nproc)"
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" "$@"
