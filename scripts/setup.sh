#!/usr/bin/env bash
# Installs what auvkit needs to build and test on Debian 12, and only what is missing.
# Non-interactive (CI=true or not); safe to run again: with everything present it takes a second.
set -euo pipefail
cd "$(dirname "$0")/.."

# Build tools and the light dependencies (auv-runner links only these).
packages=(
  cmake ninja-build g++ pkg-config ccache
  protobuf-compiler libprotobuf-dev
  libzstd-dev liblz4-dev
  libeigen3-dev libgeographiclib-dev
  nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  zstd
  libpng-dev libtiff-dev
  liblcm-dev liblcm-bin
)
# libFuzzer (make fuzz, and the bounded fuzz run of make test) needs clang and its runtime.
packages+=(
  clang libclang-rt-14-dev
)
# Heavy dependencies (desktop tools only): Embree ray casting for auv-sim.
packages+=(
  libembree-dev
)
# Map products (map-export, lib/export): GDAL for GeoTIFF/COG/BAG/netCDF, HDF5 for BAG's optional layers;
# gdal-bin (gdalinfo, gdal_grid) and GMT open the products in the tests and the gridding benchmark.
packages+=(
  libgdal-dev gdal-bin libhdf5-dev gmt
)
# Pose-graph SLAM (slam-batch, lib/slam): Ceres 2.1 (pulls SuiteSparse/CHOLMOD, glog, gflags).
packages+=(
  libceres-dev
)
# Camera registration (lib/vision: CLAHE, SIFT, homography/essential matrix): OpenCV 4.6.
packages+=(
  libopencv-dev
)
# Python 3 parses KML and CSV back in the export tests (ElementTree, csv) and runs scripts/map_accuracy.sh.
packages+=(
  python3
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm run the independent MCAP/protobuf reader in the tests; any install of them will do.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The independent reader's npm packages, pinned by package-lock.json.
if [ -f tests/node/package-lock.json ]; then
  stamp=tests/node/node_modules/.auvkit-installed
  if [ ! -f "$stamp" ] || [ tests/node/package-lock.json -nt "$stamp" ]; then
    echo "setup: npm ci in tests/node"
    (cd tests/node && npm ci --no-audit --no-fund --loglevel=error)
    touch "$stamp"
  fi
fi
