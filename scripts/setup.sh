#!/usr/bin/env bash
# Installs every Debian package autogdm needs (only the missing ones; apt is not touched when all
# are present), builds the project in Release mode into build/ and installs the tools and the
# Python package under /usr/local (as root; otherwise it says how to use them from build/).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config git
  libopencv-imgproc-dev libopencv-imgcodecs-dev
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev libpagmo-dev
  libassimp-dev libeigen3-dev
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev
  libhdf5-dev libzstd-dev zstd zlib1g-dev libopencv-videoio-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-hdf5plugin python3-numpy
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
  openfoam openmpi-bin slurm-wlm munge
  locales
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# A decimal-comma locale, so the tests can show that no number is written with a comma.
if ! locale -a 2>/dev/null | grep -qi '^de_DE\.utf-\?8$'; then
  echo "setup: generating the de_DE.UTF-8 locale for the locale tests" >&2
  if [ "$(id -u)" -eq 0 ]; then
    localedef -i de_DE -f UTF-8 de_DE.UTF-8
  else
    sudo localedef -i de_DE -f UTF-8 de_DE.UTF-8
  fi
fi

jobs=$(nproc)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=ON >/dev/null
cmake --build build -j"$jobs"

# The zstd HDF5 filter as a plugin in HDF5's default plugin folder, so h5py (with Debian's
# hdf5plugin), h5dump and other HDF5 programs read autogdm's gas and wind files.
plugin_dir="/usr/lib/$(gcc -dumpmachine)/hdf5/serial/plugins"
if [ "$(id -u)" -eq 0 ]; then
  mkdir -p "$plugin_dir"
  if ! cmp -s build/hdf5-plugins/libh5zstd.so "$plugin_dir/libh5zstd.so"; then
    install -m 0644 build/hdf5-plugins/libh5zstd.so "$plugin_dir/libh5zstd.so"
    echo "setup: installed the zstd HDF5 filter plugin into $plugin_dir" >&2
  fi
else
  echo "setup: not root; for h5py set HDF5_PLUGIN_PATH=$PWD/build/hdf5-plugins" >&2
fi

# The tools (autogdm, autogdm-bench, ...) into /usr/local/bin and `import autogdm` for the system
# python3 (/usr/local/lib/python3.X/dist-packages), so the README's commands work as typed.
if [ "$(id -u)" -eq 0 ]; then
  cmake --install build >/dev/null
  echo "setup: installed the autogdm tools into /usr/local/bin and the Python package (import autogdm)" >&2
else
  echo "setup: not root, nothing installed; use build/bin/autogdm and PYTHONPATH=$PWD/build/python" >&2
fi
