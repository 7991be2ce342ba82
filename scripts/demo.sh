#!/usr/bin/env bash
# The main job on the bundled sample data: decode a real survey logger's navigation and single-beam depth
# logs (data-samples/nav, CIDCO Hydroblock) into one .auv, check it, and show what it holds.
#   scripts/demo.sh [BUILD_DIR]      (make demo runs it after building)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bin=$build/bin
out=out/demo
mkdir -p "$out"

step() { printf '\n== %s\n$ %s\n' "$1" "$2"; }

step "decode the native logs into one .auv (format found from the content)" \
     "sonar-decode data-samples/nav/*.txt -o $out/survey.auv"
"$bin/sonar-decode" data-samples/nav/*.txt -o "$out/survey.auv"

step "what the file holds" "auvlog info $out/survey.auv"
"$bin/auvlog" info "$out/survey.auv"

step "every record and CRC checked, the index against the content" "auvlog verify $out/survey.auv"
"$bin/auvlog" verify "$out/survey.auv"

step "one minute of the fixes, cut by time through the index" \
     "auvlog cat $out/survey.auv --topic /nav/fix --start +60s --end +120s | auvlog info"
"$bin/auvlog" cat "$out/survey.auv" --topic /nav/fix --start +60s --end +120s -q | "$bin/auvlog" info

step "the depths as CSV, decoded with the schema inside the file" \
     "auvlog export $out/survey.auv --topic '^/sonar/profile/' --format csv | head -4"
"$bin/auvlog" export "$out/survey.auv" --topic '^/sonar/profile/' --format csv | head -4

step "the mission origin, and who wrote the file with what (metadata records)" \
     "auvlog info --metadata $out/survey.auv | sed -n '/^metadata/,\$p'"
"$bin/auvlog" info --metadata "$out/survey.auv" | sed -n '/^metadata/,$p'

printf '\nDemo output in %s/.\n' "$out"
