#!/usr/bin/env bash
# Installs what is missing (Debian packages), configures and builds vpsim in ./build.
# A second run on a machine that is already set up only re-runs the (incremental) build.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake ninja-build g++ python3 python3-venv
  libglm-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libopenexr-dev python3-imath libpng-dev zlib1g-dev
  libgdcm-dev libgdcm-tools libnifti2-dev libtiff-dev
  libgtest-dev libbenchmark-dev clang-format pybind11-dev
  libusb-1.0-0-dev pkg-config libassimp-dev libosmesa6-dev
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

# volume_io_formats_test converts real volumes to TIFF with tifffile (a writer independent of
# the reader) in a venv under build/ that sees the system's numpy; made only when missing.
if ! build/pyvenv/bin/python -c "import tifffile, numpy" 2>/dev/null; then
  echo "setup: installing tifffile into build/pyvenv (pip)"
  { python3 -m venv --system-site-packages build/pyvenv &&
    build/pyvenv/bin/python -m pip install -q tifffile; } ||
    echo "setup: tifffile install failed; volume_io_formats_test's conversions will be skipped (fail under CI=true)"
fi

# scripts/sweep.py and scripts/report.py (docs/exploration.md) use the packages of
# scripts/requirements.txt (Dask, pyarrow, pandas, ...), installed into the same venv only
# when one is missing.
if ! build/pyvenv/bin/python -c "import dask.distributed, pyarrow, pandas, yaml, tqdm, matplotlib, numpy, OpenEXR" 2>/dev/null; then
  echo "setup: installing scripts/requirements.txt into build/pyvenv (pip)"
  { { [ -x build/pyvenv/bin/python ] || python3 -m venv --system-site-packages build/pyvenv; } &&
    build/pyvenv/bin/python -m pip install -q -r scripts/requirements.txt; } ||
    echo "setup: requirements.txt install failed; sweep.py and report.py will not run (their tests fail)"
fi
