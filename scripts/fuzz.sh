#!/usr/bin/env bash
# Fuzzes every input parser with libFuzzer (clang, AddressSanitizer + UndefinedBehaviorSanitizer):
# installs clang if missing, builds testbench/fuzz's harnesses in ./build-fuzz and runs each for
# VPSIM_FUZZ_SECONDS (default 30) with a fixed seed, starting from the generated seed corpora
# and the checked-in crashers. A crash, sanitizer report, leak, allocation over 1 GiB or input
# over 10 s stops that harness, writes build-fuzz/fuzz-crash-<harness>-* and fails the script.
# docs/testing.md: what to do with a crasher.
#   --input-tests   first build the input layer's tests (target input_layer_tests) in the same
#                   clang ASan+UBSan tree and run them (ctest -L input): the sanitizer run of
#                   the input layer that .ci/run does, sharing the libraries the harnesses use.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_packages.sh clang libclang-rt-14-dev libomp-14-dev  # libomp: OpenMP for clang (the renderers' threads)
SECONDS_EACH=${VPSIM_FUZZ_SECONDS:-30}
if [ ! -f build-fuzz/build.ninja ]; then
  # Line tables only: sanitizer reports keep file:line, the tree compiles in about 20 % less time
  # than with full debug information (dicom.cpp 13.2 -> 10.6 CPU s).
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
    -DVPSIM_FUZZ=ON -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
fi
# --input-tests (CI) leaves the command-stream harness out: it would build the chip under the
# sanitizers (its seeds are replayed by the gcc suite's fuzz_replay_stream test).
STREAM=ON; [ "${1:-}" = "--input-tests" ] && STREAM=OFF
cmake -S . -B build-fuzz -DVPSIM_FUZZ_SECONDS="$SECONDS_EACH" -DVPSIM_FUZZ_STREAM="$STREAM" > /dev/null
if [ "${1:-}" = "--input-tests" ]; then
  cmake --build build-fuzz --parallel "$(nproc)" --target input_layer_tests
  ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1" \
  UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
    ctest --test-dir build-fuzz --output-on-failure -j"$(nproc)" -L input
fi
cmake --build build-fuzz --target fuzz
