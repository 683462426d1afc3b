#!/usr/bin/env bash
# A fuzzing campaign: every libFuzzer target in build-fuzz/bin runs a fixed number of executions
# (FUZZ_RUNS, default 10,000,000) from its committed seeds, JOBS targets at a time, and the
# figures docs/reliability.md records are printed as a Markdown table and written to
# FUZZ_OUT/results.json (default build-fuzz/campaign): executions (libFuzzer's
# stat::number_of_executed_units), wall and CPU seconds (/usr/bin/time), peak RSS, corpus size
# and crashes.
# New inputs go to FUZZ_OUT/<target>/corpus, never into tests/fuzz/corpus; a crash
# file is kept in FUZZ_OUT/<target>/ and the target's status is "crash" (exit 1).
# To replay a crash in `make test`, copy it into tests/fuzz/corpus/<target>/ (fuzz_replay.<target>).
# FUZZ_SECONDS=S also bounds each target's time (-max_total_time): a target that stops there
# short of FUZZ_RUNS is reported with the executions it reached, and the campaign fails.
#   scripts/fuzz-campaign.sh [TARGET ...]     (default: every build-fuzz/bin/fuzz_*)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
runs=${FUZZ_RUNS:-10000000}
time_limit=${FUZZ_SECONDS:+-max_total_time=$FUZZ_SECONDS}
jobs=${JOBS:-2}
out=${FUZZ_OUT:-build-fuzz/campaign}
mkdir -p "$out"
if [[ $# -gt 0 ]]; then targets=("$@"); else
  targets=(); for f in build-fuzz/bin/fuzz_*; do targets+=("${f##*/fuzz_}"); done
fi
[[ ${#targets[@]} -gt 0 && -x build-fuzz/bin/fuzz_${targets[0]} ]] ||
  { echo "fuzz-campaign: no fuzz targets in build-fuzz/bin (make fuzz builds them)" >&2; exit 2; }

run_target() {  # target -> build-fuzz/campaign/<target>/{log.txt,time.txt,status}
  local name=$1 dir=$out/$1
  rm -rf "$dir"; mkdir -p "$dir/corpus"
  local status=ok code=0
  /usr/bin/time -v -o "$dir/time.txt" "build-fuzz/bin/fuzz_$name" -runs="$runs" $time_limit -print_final_stats=1 \
    -artifact_prefix="$dir/" "$dir/corpus" "tests/fuzz/corpus/$name" > "$dir/log.txt" 2>&1 || code=$?
  # A crash leaves an artifact (crash-*, leak-*, timeout-*, oom-*); any other failure is a stop.
  if compgen -G "$dir/crash-*" > /dev/null || compgen -G "$dir/leak-*" > /dev/null ||
     compgen -G "$dir/timeout-*" > /dev/null || compgen -G "$dir/oom-*" > /dev/null; then status=crash
  elif [[ $code -ne 0 ]]; then status="stopped (exit $code)"; fi
  echo "$status" > "$dir/status"
  echo "[fuzz-campaign] $name: $status ($(grep -o 'number_of_executed_units: [0-9]*' "$dir/log.txt" | tail -n1))"
}
export -f run_target
export out runs time_limit
if [[ -z ${FUZZ_REPORT_ONLY:-} ]]; then  # FUZZ_REPORT_ONLY=1: only the table of an earlier run
  echo "[fuzz-campaign] ${#targets[@]} targets, $runs executions each, $jobs at a time"
  printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_target {}'
fi

python3 - "$out" "$runs" "${targets[@]}" <<'PY'
import json, os, re, sys
out, runs, targets = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def field(text, pattern, cast=float):
    m = re.findall(pattern, text)
    return cast(m[-1]) if m else None
def seconds(clock):  # h:mm:ss or m:ss.ss
    parts = [float(p) for p in clock.split(":")]
    return sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
rows, failed = [], 0
for name in targets:
    d = os.path.join(out, name)
    log = open(os.path.join(d, "log.txt"), errors="replace").read()
    timing = open(os.path.join(d, "time.txt")).read() if os.path.exists(os.path.join(d, "time.txt")) else ""
    status = open(os.path.join(d, "status")).read().strip()
    # A stopped run prints no final stats: its last progress line says how far it got.
    execs = field(log, r"stat::number_of_executed_units: (\d+)", int) or field(log, r"#(\d+)\s", int)
    # A run stopped from outside may have no timing at all.
    clock = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", timing)
    wall = seconds(clock.group(1)) if clock else None
    user, system = field(timing, r"User time \(seconds\): ([\d.]+)"), field(timing, r"System time \(seconds\): ([\d.]+)")
    cpu = user + system if user is not None and system is not None else None
    rss_kb = field(timing, r"Maximum resident set size \(kbytes\): (\d+)", int)
    rss_mb = rss_kb / 1024 if rss_kb else None
    corpus = len(os.listdir(os.path.join(d, "corpus")))
    crashes = [f for f in os.listdir(d) if f.startswith(("crash-", "leak-", "timeout-", "oom-"))]
    failed += status != "ok" or bool(crashes) or (execs or 0) < runs
    rows.append({"target": name, "status": status, "executions": execs, "wall_s": wall, "cpu_s": cpu,
                 "executions_per_cpu_s": execs / cpu if execs and cpu else None, "peak_rss_mb": rss_mb,
                 "new_corpus_inputs": corpus, "crash_files": crashes})
json.dump({"runs_per_target": runs, "targets": rows}, open(os.path.join(out, "results.json"), "w"), indent=2)
print("| target | executions | wall | CPU | exec/CPU-s | peak RSS | new inputs | crashes |")
print("|---|---|---|---|---|---|---|---|")
def show(value, fmt, unit=""):
    return "—" if value is None else f"{value:{fmt}}{unit}"
for r in rows:
    print(f"| `{r['target']}` | {r['executions'] or 0:,} | {show(r['wall_s'], '.0f', ' s')} | {show(r['cpu_s'], '.0f', ' s')} | "
          f"{show(r['executions_per_cpu_s'], ',.0f')} | {show(r['peak_rss_mb'], '.0f', ' MB')} | {r['new_corpus_inputs']} | "
          f"{len(r['crash_files'])}{' (' + r['status'] + ')' if r['status'] != 'ok' else ''} |")
sys.exit(1 if failed else 0)
PY
