#!/usr/bin/env bash
# Fuzzes every input parser with libFuzzer (clang, AddressSanitizer + UndefinedBehaviorSanitizer):
# installs clang if missing, builds testbench/fuzz's harnesses in ./build-fuzz and runs each for
# VPSIM_FUZZ_SECONDS (default 30) with a fixed seed, starting from the generated seed corpora
# and the checked-in crashers. A crash, sanitizer report, leak, allocation over 1 GiB or input
# over 10 s stops that harness, writes build-fuzz/fuzz-crash-<harness>-* and fails the script.
# docs/testing.md: what to do with a crasher.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_packages.sh clang libclang-rt-14-dev
SECONDS_EACH=${VPSIM_FUZZ_SECONDS:-30}
if [ ! -f build-fuzz/build.ninja ]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DVPSIM_FUZZ=ON -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
fi
cmake -S . -B build-fuzz -DVPSIM_FUZZ_SECONDS="$SECONDS_EACH" > /dev/null
cmake --build build-fuzz --target fuzz
