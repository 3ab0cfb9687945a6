#!/usr/bin/env bash
# Installs what is missing (Debian packages), configures and builds vpsim in ./build.
# A second run on a machine that is already set up only re-runs the (incremental) build.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake ninja-build g++ python3
  libglm-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libopenexr-dev python3-imath libpng-dev zlib1g-dev
  libgdcm-dev libgdcm-tools libnifti2-dev
  libgtest-dev libbenchmark-dev clang-format
)
# python3-imath and libgdcm-tools are needed only because Debian's CMake config files of
# Imath and GDCM refer to files those packages install.

bash scripts/install_packages.sh "${PACKAGES[@]}"

BUILD_TYPE=${VPSIM_BUILD_TYPE:-Release}
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE"
fi
cmake --build build --parallel "$(nproc)"

# scripts/error_vs_runtime.py plots with matplotlib (and numpy) for the python3 on PATH;
# installed only when missing, so a second run costs one import.
if ! python3 -c "import matplotlib, numpy" 2>/dev/null; then
  echo "setup: installing matplotlib and numpy (pip)"
  python3 -m pip install -q matplotlib numpy || echo "setup: pip install failed; error_vs_runtime.py will write its table without the plot"
fi
