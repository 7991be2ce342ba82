#!/usr/bin/env bash
# The pose-graph benchmark table of docs/slam/results.md: accuracy (the SE-Sync objective F and chi2) and
# speed of `slam-batch solve` on the standard graphs, beside the figures issue 7 quotes for g2o, Ceres, GTSAM
# and SE-Sync. Run it as
#   scripts/bench_slam.sh BUILD_DIR [REPEATS]
# BUILD_DIR holds bin/slam-batch (it is built if missing or stale). Every graph is solved with --init chordal
# and with --init none (the file's own guess; for files without vertex records the reader composes the
# edges in order, and the table says so), REPEATS times each (default 3), pinned to one core with
# `taskset -c 0`. The table shows the median over repeats of the solver's own time (init_seconds +
# solver_seconds from --json) and of the process wall time measured here (reading, checks, writing
# included). It prints the machine and the table and leaves them, with one JSON line per run, in
# BUILD_DIR/bench-results/slam/ (results.md, results.jsonl).
#
# Environment:
#   AUVKIT_SHARED_DATA        the shared data directory (default REPO/../shared/data; graphs in posegraph/)
#   AUVKIT_BENCH_TIMEOUT_S    cap on one run, seconds (default 90); a capped run is shown as "timeout"
#
# GTSAM and g2o are not packaged in Debian 12 and are not installed here: their figures in the table are
# quoted from issue 7, not measured by this script.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[ $# -ge 1 ] || { echo "usage: scripts/bench_slam.sh BUILD_DIR [REPEATS]" >&2; exit 2; }
build=$(cd "$1" && pwd)
repeats=${2:-3}
case $repeats in '' | *[!0-9]* | 0) echo "bench_slam: REPEATS = '$repeats', must be a positive integer" >&2; exit 2 ;; esac
data=${AUVKIT_SHARED_DATA:-$root/../shared/data}/posegraph
timeout_s=${AUVKIT_BENCH_TIMEOUT_S:-90}
bin=$build/bin/slam-batch
out=$build/bench-results/slam

say() { echo "bench_slam: $*" >&2; }
die() { echo "bench_slam: $*" >&2; exit 1; }

[ -d "$data" ] || die "no benchmark graphs at $data (set AUVKIT_SHARED_DATA)"
command -v python3 >/dev/null || die "python3 is needed to build the table"
command -v taskset >/dev/null || die "taskset (util-linux) is needed to pin runs to one core"
cmake --build "$build" --target slam-batch >/dev/null || die "cannot build slam-batch in $build"

mkdir -p "$out"
results=$out/results.jsonl
: >"$results"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# name|path under posegraph/|extra solve options
graphs=(
  "torus3D|se-sync/torus3D.g2o|"
  "sphere2500|se-sync/sphere2500.g2o|"
  "parking-garage|se-sync/parking-garage.g2o|"
  "cubicle|se-sync/cubicle.g2o|"
  "sphere_bignoise_vertex3|se-sync/sphere_bignoise_vertex3.g2o|"
  "city10000|se-sync/city10000.g2o|"
  "intel|se-sync/intel.g2o|"
  "smallGrid3D|se-sync/smallGrid3D.g2o|"
  "ais2klinik|se-sync/ais2klinik.g2o|"
  "MIT|se-sync/MIT.g2o|"
  "CSAIL|se-sync/CSAIL.g2o|"
  "manhattan|se-sync/manhattan.g2o|"
  "kitti_00|se-sync/kitti_00.g2o|"
  "M3500 (TORO)|mrob/M3500.txt|"
  "sphere2500 (iSAM)|isam/sphere2500.txt|"
  "newcollege_long (pcm)|vertigo/newcollege/newcollege_long.g2o|--outliers pcm"
)

# The machine, for the report.
python3 - "$results" <<EOF
import json, sys
with open(sys.argv[1], "a") as f:
    f.write(json.dumps({"kind": "machine", "nproc": int("$(nproc)"),
        "cpu": """$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')""",
        "date": "$(date -u '+%Y-%m-%d %H:%M UTC')", "load": "$(cut -d' ' -f1-3 /proc/loadavg)",
        "commit": "$(git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)",
        "build_type": "$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")",
        "repeats": $repeats, "timeout_s": $timeout_s}) + "\n")
EOF

for entry in "${graphs[@]}"; do
  IFS='|' read -r name path extra <<<"$entry"
  file=$data/$path
  if [ ! -f "$file" ]; then
    say "missing $file: skipped"
    printf '{"kind":"missing","graph":"%s","file":"%s"}\n' "$name" "$file" >>"$results"
    continue
  fi
  for init in chordal none; do
    for ((round = 1; round <= repeats; round++)); do
      say "$name --init $init (run $round of $repeats)"
      rc=0
      t0=$(date +%s.%N)
      # shellcheck disable=SC2086 # $extra is a list of options
      timeout "$timeout_s" taskset -c 0 "$bin" solve "$file" --init "$init" $extra --json -q \
        -o "$tmp/solved.g2o" >"$tmp/summary.json" 2>"$tmp/stderr" || rc=$?
      t1=$(date +%s.%N)
      python3 - "$results" "$name" "$path" "$init" "$round" "$rc" "$t0" "$t1" "$tmp/summary.json" \
        "$tmp/stderr" "$extra" <<'EOF'
import json, sys
results, name, path, init, rnd, rc, t0, t1, summary, stderr, extra = sys.argv[1:]
try:
    with open(summary) as f:
        out = json.loads(f.read().strip() or "null")
except ValueError:
    out = None
with open(stderr, errors="replace") as f:
    err = f.read()[-2000:]
row = {"kind": "run", "graph": name, "file": path, "init": init, "options": extra, "round": int(rnd),
       "rc": int(rc), "timed_out": int(rc) == 124, "wall_s": float(t1) - float(t0), "out": out}
if int(rc) != 0:
    row["stderr"] = err
with open(results, "a") as f:
    f.write(json.dumps(row) + "\n")
EOF
      [ "$rc" = 0 ] || say "$name --init $init: exit code $rc$([ "$rc" = 124 ] && echo " (timeout after ${timeout_s} s)")"
    done
  done
done

# The table.
python3 - "$results" "$out/results.md" <<'EOF'
import json, statistics, sys

# Published figures quoted from issue 7 (objective F of SE-Sync at each solver's solution, from the file's
# initial guess unless said otherwise). Not measured here: GTSAM and g2o are not installed.
published = {
    "torus3D": "g2o 57851; Ceres pose_graph_3d 45112; GTSAM LM 58008; GTSAM chordal 24231; SE-Sync 24230",
    "sphere2500": "g2o 2130; Ceres/GTSAM 1730; SE-Sync 1687",
    "city10000": "g2o 2210; GTSAM odometry 1.8e7; Ceres 649.4; SE-Sync 638.6",
    "parking-garage": "GTSAM 1.2661; SE-Sync 1.263",
    "intel": "Ceres (corrected whitening) 53.82",
}

rows = [json.loads(l) for l in open(sys.argv[1])]
machine = next(r for r in rows if r["kind"] == "machine")
runs = [r for r in rows if r["kind"] == "run"]


def fmt(x):
    if x is None:
        return "-"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1e6:
        return f"{x:.3e}"
    if a >= 100:
        return f"{x:.1f}"
    if a >= 1:
        return f"{x:.4g}" if a < 10 else f"{x:.2f}"
    return f"{x:.4g}"


lines = []
lines.append(f"Machine: {machine['nproc']} cores ({machine['cpu']}), runs pinned to core 0 with taskset; "
             f"{machine['date']}; load before the run {machine['load']}; git {machine['commit']}; "
             f"build {machine['build_type']}; {machine['repeats']} runs per row (medians), "
             f"each capped at {machine['timeout_s']} s.")
lines.append("")
lines.append("F = SE-Sync objective (Rosen et al. 2019), chi2 = sum of squared whitened residuals with the full "
             "information. 'solve s' = median init_seconds + solver_seconds reported by slam-batch; "
             "'wall s' = median process wall time measured by the script (read, checks, init, solve, write). "
             "Published figures are QUOTED from issue 7, not measured here (GTSAM and g2o are not packaged in "
             "Debian 12 and are not installed).")
lines.append("")
lines.append("| graph | poses | edges | init | F file guess | F after init | chi2 after init | F solution | chi2 solution | iter | "
             "solve s | wall s | converged | notes | published (quoted, F) |")
lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
order = []
for r in runs:
    key = (r["graph"], r["init"])
    if key not in order:
        order.append(key)
for graph, init in order:
    rs = [r for r in runs if r["graph"] == graph and r["init"] == init]
    ok = [r for r in rs if r["rc"] in (0, 4) and r["out"]]
    notes = []
    if not ok:
        why = "timeout" if any(r["timed_out"] for r in rs) else f"exit {rs[0]['rc']}"
        lines.append(f"| {graph} | - | - | {init} | - | - | - | - | - | - | - | "
                     f"{fmt(statistics.median(r['wall_s'] for r in rs))} | - | {why} (all {len(rs)} runs) | "
                     f"{published.get(graph, '')} |")
        continue
    if len(ok) < len(rs):
        notes.append(f"{len(rs) - len(ok)} of {len(rs)} runs failed/timed out")
    o = ok[0]["out"]
    obj = o.get("objective", {})
    def F(stage, k="sesync_F"):
        return obj.get(stage, {}).get(k)
    # F and chi2 must not depend on the run; say so if they do.
    finals = {round(r["out"]["objective"]["solution"]["sesync_F"], 6) for r in ok}
    if len(finals) > 1:
        notes.append(f"F differs between runs: {sorted(finals)}")
    if o.get("initial_guess"):
        notes.append("file guess: " + o["initial_guess"].replace("|", "/"))
    if o.get("information_repaired"):
        notes.append(f"{o['information_repaired']} information matrices repaired")
    if o.get("information_rejected"):
        notes.append(f"{o['information_rejected']} factors rejected")
    if "pcm_rejected" in o:
        notes.append(f"PCM rejected {o['pcm_rejected']} loop closures")
    if o.get("exit_code", 0) != 0:
        notes.append(f"exit {o['exit_code']}")
    solve_s = statistics.median(r["out"].get("init_seconds", 0.0) + r["out"].get("solver_seconds", 0.0) for r in ok)
    wall_s = statistics.median(r["wall_s"] for r in ok)
    f_init = F("initialised") if init != "none" else None
    lines.append(
        f"| {graph} | {o['poses']} | {o['edges']} | {init} | {fmt(F('file_guess'))} | "
        f"{fmt(f_init) if init != 'none' else '(= file guess)'} | "
        f"{fmt(F('initialised', 'chi2')) if init != 'none' else fmt(F('file_guess', 'chi2'))} | {fmt(F('solution'))} | "
        f"{fmt(F('solution', 'chi2'))} | {o.get('iterations')} | {solve_s:.3f} | {wall_s:.3f} | "
        f"{'yes' if o.get('converged') else 'no'} | {'; '.join(notes)} | {published.get(graph, '') if init == 'chordal' else ''} |")
text = "\n".join(lines) + "\n"
open(sys.argv[2], "w").write(text)
print(text, end="")
EOF
say "table and raw results in $out/"
