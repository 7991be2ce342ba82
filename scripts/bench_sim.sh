#!/usr/bin/env bash
# Speed of auv-sim (issue 3: faster than real time on one core for a 1-hour lawnmower survey with
# side-scan, forward-looking sonar and navigation), as docs/benchmarks.md reports it:
#   scripts/bench_sim.sh BUILD_DIR
# Builds auv-sim and sim_bench, then, pinned to one core (taskset -c $AUVKIT_BENCH_SIM_CPU):
#   1. auv-sim over bench/scenarios/lawnmower_1h.json (3600 simulated s) and two variants of it written to
#      temporary files, the FLS removed and the side-scan removed, so the cost of each sonar shows, and the
#      full scenario written uncompressed (the cost of zstd) and for 0.1 s (the start-up); each
#      run's wall, user and sys time and its --json summary (simulated_s, messages, real_time_factor).
#      The real-time factor is simulated_s / (user + sys) as well as simulated_s / wall: the machine is
#      shared, CPU time is the steadier figure.
#   2. sim_bench (Google Benchmark): ray casting rays/s, Embree beside eval::MeshTree.
# Prints the tables and appends JSON lines to BUILD_DIR/bench-results/sim.jsonl (one "run" stamp per
# invocation; sim_bench's own JSON in sim_bench.json). A full run takes about 3.5 x the 1-hour run's CPU time
# plus a minute (~12 minutes here). The outputs (3.5 GB for the full scenario, ~6 GB uncompressed) go to a
# temporary directory, one at a time, deleted at the end.
#
# Environment:
#   AUVKIT_BENCH_SIM_DURATION_S  simulated seconds (default: the scenario's 3600); smaller for a quick look
#   AUVKIT_BENCH_SIM_VARIANTS=0  only the full scenario (no breakdown)
#   AUVKIT_BENCH_SIM_CPU         the core to pin to (default 0)
#   AUVKIT_BENCH_DIR             where the temporary outputs go (default BUILD_DIR/bench-data)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
out=$build/bench-results
data=${AUVKIT_BENCH_DIR:-$build/bench-data}
duration=${AUVKIT_BENCH_SIM_DURATION_S:-}
variants=${AUVKIT_BENCH_SIM_VARIANTS:-1}
cpu=${AUVKIT_BENCH_SIM_CPU:-0}
scenario=$root/bench/scenarios/lawnmower_1h.json
sim=$build/bin/auv-sim
sim_bench=$build/bench/sim_bench

say() { echo "bench_sim: $*" >&2; }
die() { echo "bench_sim: $*" >&2; exit 1; }

cmake --build "$build" --target auv-sim sim_bench >/dev/null ||
  die "cannot build auv-sim and sim_bench in $build (configured with -DAUVKIT_BUILD_BENCH=OFF?)"
command -v taskset >/dev/null || die "taskset (util-linux) is needed to pin the runs to one core"
command -v python3 >/dev/null || die "python3 is needed for the scenario variants and the tables"

mkdir -p "$out" "$data"
tmp=$(mktemp -d "$data/bench_sim.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
results=$out/sim.jsonl
run=$(date -u +%Y-%m-%dT%H:%M:%SZ)
lines=$tmp/lines.jsonl
: >"$lines"

# The machine, for the report.
printf '{"kind":"machine","run":"%s","nproc":%s,"cpu":"%s","pinned_cpu":%s,"os":"%s","compiler":"%s","build_type":"%s","load":"%s","commit":"%s"}\n' \
  "$run" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')" "$cpu" \
  "$(sed -n 's/^PRETTY_NAME="\(.*\)"/\1/p' /etc/os-release)" "$(c++ --version | head -1)" \
  "$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")" "$(cut -d' ' -f1-3 /proc/loadavg)" \
  "$(git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)" >>"$lines"

# The variants: the scenario without the sensor of one type (the file's // comment lines dropped: Python's
# json has no comments, and the scenario has none inside the object).
python3 - "$scenario" "$tmp" <<'EOF'
import json, sys
src, tmp = sys.argv[1], sys.argv[2]
text = "\n".join(l for l in open(src) if not l.lstrip().startswith("//"))
s = json.loads(text)
for name, drop in (("full", None), ("no_fls", "fls"), ("no_sidescan", "sidescan")):
    v = dict(s)
    v["name"] = s["name"] if drop is None else s["name"] + "_" + name
    v["sensors"] = [x for x in s["sensors"] if x["type"] != drop]
    json.dump(v, open(f"{tmp}/{name}.json", "w"), indent=1)
EOF

# "startup" is the full scenario for 0.1 simulated s: reading it, building the world and the Embree scene,
# opening the output; included in every other run's time.
# "uncompressed" is the full scenario with --compression none (~6 GB written): what zstd costs.
cases="startup full"
[ "$variants" = 1 ] && cases="startup full no_fls no_sidescan uncompressed"
for c in $cases; do
  d=$duration
  file=$c
  extra=()
  [ "$c" = startup ] && d=0.1 && file=full
  [ "$c" = uncompressed ] && file=full && extra=(--compression none)
  say "auv-sim $c (${d:-3600} simulated s, pinned to core $cpu)"
  args=("$tmp/$file.json" -o "$tmp/out.auv" --json "${extra[@]}")
  [ -n "$d" ] && args+=(--duration "$d")
  TIMEFORMAT='%R %U %S'
  if ! { time taskset -c "$cpu" "$sim" "${args[@]}" >"$tmp/summary.json" 2>"$tmp/err"; } 2>"$tmp/time"; then
    cat "$tmp/err" >&2
    die "auv-sim failed on the $c variant"
  fi
  read -r wall user sys <"$tmp/time"
  bytes=$(stat -c %s "$tmp/out.auv")
  rm -f "$tmp/out.auv"
  printf '{"kind":"sim","run":"%s","case":"%s","wall_s":%s,"user_s":%s,"sys_s":%s,"output_bytes":%s,"out":%s}\n' \
    "$run" "$c" "$wall" "$user" "$sys" "$bytes" "$(tail -1 "$tmp/summary.json")" >>"$lines"
done

say "sim_bench (Google Benchmark, pinned to core $cpu)"
taskset -c "$cpu" "$sim_bench" --benchmark_min_time=1 --benchmark_repetitions=3 \
  --benchmark_out="$out/sim_bench.json" --benchmark_out_format=json >"$out/sim_bench.txt" 2>&1 ||
  { cat "$out/sim_bench.txt" >&2; die "sim_bench failed"; }

# Tables; the raw lines get the derived figures and the sim_bench medians.
python3 - "$lines" "$out/sim_bench.json" "$run" <<'EOF'
import json, statistics, sys
lines, bench_json, run = sys.argv[1], sys.argv[2], sys.argv[3]
rows = [json.loads(l) for l in open(lines)]
m = rows[0]
print(f"machine: {m['nproc']} x {m['cpu']}, pinned to core {m['pinned_cpu']}, load {m['load']}, "
      f"{m['build_type']}, {m['compiler']}, commit {m['commit']}\n")
print("| case | simulated s | messages | output MB | wall s | user + sys s | RTF (wall) | RTF (CPU) | CPU s per simulated h |")
print("|---|---|---|---|---|---|---|---|---|")
full_cpu = None
startup_cpu = None
for r in rows[1:]:
    o, cpu = r["out"], r["user_s"] + r["sys_s"]
    r["cpu_s"] = cpu
    r["rtf_wall"] = o["simulated_s"] / r["wall_s"]
    r["rtf_cpu"] = o["simulated_s"] / cpu
    print(f"| {r['case']} | {o['simulated_s']:.1f} | {o['messages']} | {r['output_bytes'] / 1e6:.0f} | {r['wall_s']:.1f} "
          f"| {cpu:.1f} | {r['rtf_wall']:.2f} | {r['rtf_cpu']:.2f} | {3600 * cpu / o['simulated_s']:.0f} |")
    if r["case"] == "full":
        full_cpu = cpu / o["simulated_s"]
    if r["case"] == "startup":
        startup_cpu = cpu
print()
for r in rows[1:]:
    if r["case"] == "full" and startup_cpu is not None and r["out"]["simulated_s"] > 1:
        r["rtf_cpu_after_startup"] = r["out"]["simulated_s"] / (r["cpu_s"] - startup_cpu)
        print(f"full run without the start-up ({startup_cpu:.1f} CPU s): RTF (CPU) {r['rtf_cpu_after_startup']:.2f}")
for r in rows[1:]:
    if r["case"] in ("no_fls", "no_sidescan") and full_cpu:
        per = r["cpu_s"] / r["out"]["simulated_s"]
        sonar = {"no_fls": "the FLS", "no_sidescan": "the side-scan"}[r["case"]]
        print(f"{sonar}: {100 * (full_cpu - per) / full_cpu:.0f} % of the full run's CPU time "
              f"({3600 * (full_cpu - per):.0f} CPU s per simulated hour)")
    if r["case"] == "uncompressed" and full_cpu:
        per = r["cpu_s"] / r["out"]["simulated_s"]
        print(f"zstd compression of the output: {100 * (full_cpu - per) / full_cpu:.0f} % of the full run's CPU time "
              f"({3600 * (full_cpu - per):.0f} CPU s per simulated hour)")
bench = json.load(open(bench_json))
med = {}
for b in bench["benchmarks"]:
    if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median":
        med[b["run_name"]] = b
print("\n| fan | Embree rays/s | MeshTree rays/s | Embree / MeshTree | hit fraction |")
print("|---|---|---|---|---|")
out = []
for fan in ("sidescan", "fls"):
    e, t = med.get(f"Cast/Embree/{fan}"), med.get(f"Cast/MeshTree/{fan}")
    if not e or not t:
        continue
    print(f"| {fan} | {e['rays_per_s'] / 1e6:.2f} M | {t['rays_per_s'] / 1e6:.2f} M | "
          f"{e['rays_per_s'] / t['rays_per_s']:.2f} | {e['hit_fraction']:.3f} |")
    out.append({"kind": "raycast", "run": run, "fan": fan, "embree_rays_per_s": e["rays_per_s"],
                "mesh_tree_rays_per_s": t["rays_per_s"], "ratio": e["rays_per_s"] / t["rays_per_s"]})
# The raw lines again, with the derived figures (cpu_s, rtf_wall, rtf_cpu) and the ray casting medians.
with open(lines, "w") as f:
    for r in rows + out:
        f.write(json.dumps(r) + "\n")
EOF
cat "$lines" >>"$results"
say "raw results appended to $results (sim_bench: $out/sim_bench.json, sim_bench.txt)"
