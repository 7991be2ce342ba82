#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time over a seed
# corpus taken from the shared conformance inputs and real files.
#   scripts/fuzz.sh [SECONDS_PER_TARGET]     (default 60)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${FUZZ_SECONDS:-60}}
build=${FUZZ_BUILD:-build-fuzz}
data=${AUVKIT_SHARED_DATA:-../shared/data}

need=()
command -v clang++ >/dev/null 2>&1 || need+=(clang)
dpkg-query -W -f='${Status}' libclang-rt-14-dev 2>/dev/null | grep -q "install ok installed" || need+=(libclang-rt-14-dev)
if [ ${#need[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DAUVKIT_FUZZ=ON -DAUVKIT_BUILD_TESTS=OFF \
  -DAUVKIT_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
targets=$(sed -n 's/^auvkit_add_fuzzer(\([a-z0-9_]*\).*/\1/p' fuzz/CMakeLists.txt)
cmake --build "$build" -j "$(nproc)" --target $targets

status=0
for t in $targets; do
  corpus=$(mktemp -d)
  case "$t" in
    fuzz_mcap) [ -d "$data/mcap-conformance" ] && find "$data/mcap-conformance" -name '*.mcap' -exec cp {} "$corpus/" \; ;;
    *) [ -d "$data/real" ] && find "$data/real" -type f ! -name '*.md' -size -1024k -exec cp {} "$corpus/" \; ;;
  esac
  echo "fuzz: $t for ${seconds}s over $(ls "$corpus" | wc -l) seed inputs"
  if ! "$build/fuzz/$t" -max_total_time="$seconds" -rss_limit_mb=4096 -max_len=1048576 \
       -artifact_prefix="$build/fuzz/$t-" "$corpus" 2>"$build/fuzz/$t.log"; then
    echo "fuzz: $t FAILED, see $build/fuzz/$t.log and the crash input $build/fuzz/$t-*" >&2
    status=1
  fi
  grep -E "^#[0-9]+.*DONE|stat::number_of_executed_units" "$build/fuzz/$t.log" | tail -1 || true
  rm -rf "$corpus"
done
exit $status
