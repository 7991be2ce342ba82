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
targets=$(ninja -C "$build" -t targets all | sed -n 's|^fuzz/\(fuzz_[a-z0-9_]*\): .*|\1|p' | sort -u)
cmake --build "$build" -j "$(nproc)" --target $targets

# Seeds: the real files of the target's format (their first 256 KiB: a cut file is a good seed too).
seed() {  # seed DIR PATTERN...
  local dir=$1; shift
  [ -d "$dir" ] || return 0
  for pattern in "$@"; do
    find "$dir" -type f -name "$pattern" ! -name '*.md' -print0 |
      while IFS= read -r -d '' f; do head -c 262144 "$f" >"$corpus/$(basename "$f")"; done
  done
}

seed_graphs() {  # fuzz_graph_io: the harness's first byte picks the reader (0 g2o, 1 TORO, 2 iSAM)
  [ -d "$data/posegraph" ] || return 0
  local f tag
  while IFS= read -r -d '' f; do
    case "$f" in *.g2o) tag='\000' ;; *.graph | *.toro) tag='\001' ;; *) tag='\002' ;; esac
    { printf "$tag"; head -c 262144 "$f"; } >"$corpus/$(basename "$f")"
  done < <(find "$data/posegraph" -type f \( -name '*.g2o' -o -name '*.graph' -o -name '*.toro' -o -name '*.txt' \) \
             -size -400k -print0)
}

status=0
for t in $targets; do
  corpus=$(mktemp -d)
  case "$t" in
    fuzz_mcap) seed "$data/mcap-conformance" '*.mcap' ;;
    fuzz_mesh_io) seed "$data/meshes" '*.ply' '*.obj' '*.stl' ;;
    fuzz_graph_io) seed_graphs ;;
    fuzz_cascade_model) seed data-samples/models '*.txt' ;;
    fuzz_decode_xtf) seed "$data/real/xtf" '*' ;;
    fuzz_decode_gsf) seed "$data/real/gsf" '*' ;;
    fuzz_decode_kongsberg_all) seed "$data/real/kongsberg" '*' ;;
    fuzz_decode_oculus) seed "$data/real/oculus" '*' ;;
    fuzz_decode_nav_*) seed "$data/real/nav" '*'; seed data-samples/nav '*' ;;
    *) seed "$data/real" '*' ;;
  esac
  echo "fuzz: $t for ${seconds}s over $(ls "$corpus" | wc -l) seed inputs"
  if ! "$build/fuzz/$t" -max_total_time="$seconds" -rss_limit_mb=4096 -max_len=1048576 \
       -artifact_prefix="$build/fuzz/$t-" "$corpus" 2>"$build/fuzz/$t.log"; then
    echo "fuzz: $t FAILED, see $build/fuzz/$t.log and the crash input $build/fuzz/$t-*" >&2
    tail -30 "$build/fuzz/$t.log" >&2
    status=1
  fi
  grep -E "^#[0-9]+.*DONE|stat::number_of_executed_units" "$build/fuzz/$t.log" | tail -1 || true
  rm -rf "$corpus"
done
exit $status
