#!/usr/bin/env bash
# `make bench-corpus`: the corpus cost on the two fixed benchmark logs, with its floors.
#   scripts/bench-corpus.sh [BENCH_DIR]     (default build/bench-corpus; BUILD=<build dir>,
#                                            REPEAT=<runs per figure, default 3>)
#
# 1. Simulates the two logs once and keeps them in BENCH_DIR/logs-<key> (re-runs reuse them; the
#    key covers the simulator's options and its sources): a procedural town (seed 23, 8 s) and
#    real-log mode on the shared log 7fab2350 (8 s).
# 2. Runs every stage of every log alone with --threads 1 under /usr/bin/time -v, REPEAT times:
#    CPU seconds (user + sys), wall seconds and peak RSS, medians.
#    The same for a procedural log twice as long (seed 23, 16 s), to show that the cost per frame
#    and the peak RSS do not grow with the log.
# 3. Runs the whole `make corpus` with -j2 and 2 threads per stage, and with -j1 and one thread,
#    REPEAT times each, alternating, each from scratch.
# 4. Measures the floors on the same logs and outputs (tbv-bench-floors: JPEG decode, the depth
#    buffer of the ground mesh rasterised into each cast image, encode of the outputs; and Embree
#    packet casting of the same rays for comparison) and reads the shard bytes per frame.
# 5. Prints the table (scripts/bench_corpus_table.py) and writes BENCH_DIR/results.json.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
bench=$(realpath -m "${1:-${BUILD:-build}/bench-corpus}")
bin=$(realpath "${BUILD:-build}/bin")
repeat=${REPEAT:-3}
config=configs/default.yaml
sample_log=$(realpath -m "${TBV_SAMPLE_DATA:-../shared/data}/av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede")
seconds=8
for exe in tbv-simulate tbv-ingest tbv-shard tbv-bench-floors; do
  [[ -x "$bin/$exe" ]] || { echo "bench-corpus: $bin/$exe not found (run make build)" >&2; exit 2; }
done
[[ -d "$sample_log" ]] || { echo "bench-corpus: the shared log $sample_log is missing" >&2; exit 2; }
command -v /usr/bin/time > /dev/null || { echo "bench-corpus: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
mkdir -p "$bench"

# ---- 1. the logs (cached) ------------------------------------------------------------------
sim_key=$( { echo "seed 23 duration $seconds; from-log $(basename "$sample_log") duration $seconds"
             git ls-files -s pipeline/sim stages/simulate configs/sim.yaml 2> /dev/null || true; } |
           sha256sum | cut -c1-12)
logs="$bench/logs-$sim_key"
if [[ ! -f "$logs/ids.txt" ]]; then
  echo "== simulating the benchmark logs into $logs (once; later runs reuse them)"
  rm -rf "$logs" "$logs.partial"
  mkdir -p "$logs.partial"
  proc_id=$("$bin/tbv-simulate" --out "$logs.partial" --seed 23 --duration "$seconds" | tail -n1)
  real_id=$("$bin/tbv-simulate" --out "$logs.partial" --from-log "$sample_log" --duration "$seconds" | tail -n1)
  printf 'procedural_seed_23 %s\nreal_log_7fab2350 %s\n' "$proc_id" "$real_id" > "$logs.partial/ids.txt"
  mv "$logs.partial" "$logs"
fi
echo "== logs: $logs"
double="$bench/logs-2x-$sim_key"  # the linearity check: the procedural log, twice as long
if [[ ! -f "$double/ids.txt" ]]; then
  echo "== simulating the 2x procedural log into $double (once)"
  rm -rf "$double" "$double.partial"
  mkdir -p "$double.partial"
  double_id=$("$bin/tbv-simulate" --out "$double.partial" --seed 23 --duration $((2 * seconds)) | tail -n1)
  printf 'procedural_seed_23_2x %s\n' "$double_id" > "$double.partial/ids.txt"
  mv "$double.partial" "$double"
fi

# ---- helpers ------------------------------------------------------------------------------
# timed OUTFILE CMD...: runs CMD under /usr/bin/time -v and appends "cpu_s wall_s rss_kb" to OUTFILE.
timed() {
  local out=$1; shift
  local report; report=$(mktemp)
  /usr/bin/time -v -o "$report" "$@" > /dev/null 2> "$report.stderr" || {
    echo "bench-corpus: '$*' failed:" >&2; tail -n 20 "$report.stderr" >&2; exit 1; }
  awk -F': ' '/User time/ {u = $2} /System time/ {s = $2} /Maximum resident/ {m = $2}
              /Elapsed \(wall clock\)/ { n = split($2, p, ":"); w = 0; for (i = 1; i <= n; ++i) w = w * 60 + p[i] }
              END { printf "%.3f %.3f %d\n", u + s, w, m }' "$report" >> "$out"
  rm -f "$report" "$report.stderr"
}

# The per-log stages in the order make runs them, then the shard step when it is not one of them.
stages=$(make --no-print-directory -s print-log-stages BUILD="${BUILD:-build}")
[[ " $stages " == *" shard "* ]] || stages="$stages shard"

run_stage() {  # run_stage STAGE LOG_DIR OUT
  local exe="$bin/tbv-$1" threads=()
  "$exe" --help 2>&1 | grep -q -- '--threads' && threads=(--threads 1)
  "$exe" --config "$config" --out "$3" "${threads[@]}" -q "$2"
}
export -f run_stage
export bin config

# ---- 2. every stage alone, one thread -------------------------------------------------------
times="$bench/times"
rm -rf "$times" && mkdir -p "$times"
stages_alone() {  # stages_alone IDS_FILE OUT: every stage of every log listed, REPEAT runs each
  local logs_dir; logs_dir=$(dirname "$1")
  rm -rf "$2"
  while read -r name id; do
    for stage in $stages; do
      echo "== $name: $stage alone, 1 thread, $repeat runs"
      for ((i = 0; i < repeat; ++i)); do
        timed "$times/$name.$stage" bash -c 'run_stage "$@"' _ "$stage" "$logs_dir/$id" "$2"
      done
    done
  done < "$1"
}
one="$bench/out-1thread"
two="$bench/out-2x"
stages_alone "$logs/ids.txt" "$one"
stages_alone "$double/ids.txt" "$two"
read -r double_name double_id < "$double/ids.txt"

# ---- 3. the whole make corpus: -j2 with 2 threads per stage, and the same job on one thread --
# Runs alternate between the two, so that a drift of the machine's speed hits both alike.
for ((i = 0; i < repeat; ++i)); do
  echo "== make corpus -j2 TBV_THREADS=2, run $((i + 1)) of $repeat"
  rm -rf "$bench/out-corpus"
  timed "$times/corpus" make --no-print-directory corpus SKIP_BUILD=1 BUILD="${BUILD:-build}" LOGS="$logs" \
    OUT="$bench/out-corpus" CONFIG="$config" TBV_THREADS=2 -j2
  echo "== make corpus -j1 TBV_THREADS=1, run $((i + 1)) of $repeat"
  rm -rf "$bench/out-corpus-1thread"
  timed "$times/corpus-1thread" make --no-print-directory corpus SKIP_BUILD=1 BUILD="${BUILD:-build}" \
    LOGS="$logs" OUT="$bench/out-corpus-1thread" CONFIG="$config" TBV_THREADS=1 -j1
done
rm -rf "$bench/out-corpus-1thread"

# ---- 4. floors and bytes --------------------------------------------------------------------
echo "== floors (decode, mesh rasterisation, Embree casting, encode of the outputs), 1 thread"
log_dirs=()
while read -r name id; do log_dirs+=("$logs/$id"); done < "$logs/ids.txt"
"$bin/tbv-bench-floors" --config "$config" --out "$one" "${log_dirs[@]}" > "$bench/floors.jsonl"

# ---- 5. the table ---------------------------------------------------------------------------
python3 scripts/bench_corpus_table.py --logs "$logs" --times "$times" --floors "$bench/floors.jsonl" \
  --corpus "$bench/out-corpus" --stages "$stages" --json "$bench/results.json" \
  --double "$double_name" "$double_id" "$two"
