#!/usr/bin/env bash
# Kill anywhere: `make corpus` killed with SIGKILL (its whole process group) at KILLS random
# moments, each aimed inside one step of the run, re-run after each, ends byte-identical (shards
# and manifest) to an uninterrupted run, and no kill leaves a half-written file published.
#
#   1. an uninterrupted `make corpus -j2` on two short simulated logs (the reference, A);
#   2. KILLS times (default 3: ortho, shard, the manifest merge; `make soak` runs 24, three per
#      step): pick the target step, cycling over every per-log stage of `make print-log-stages`
#      and the merge (tbv-manifest); start `make corpus -j2` on OUT B under setsid; when a
#      process of the target step has started, wait a random fraction (0 to 0.7, drawn from a
#      seeded RANDOM, so the sequence is reproducible) of that step's time in the reference run,
#      stop the group (SIGSTOP), record which tbv-* processes are alive, SIGKILL the group. A
#      kill is a hit when a process of the target step was alive; a miss is retried (up to 5
#      more kills).
#      After every kill, tests/e2e/check_published.py B: every published stage folder holds
#      exactly the files its record lists with their sha256, every stamp is whole, every shard
#      reads to its end, and a manifest, if there is one, verifies.
#      When the target step has completed for every log, its outputs are removed first (the
#      stage folders and stamps of that stage; for the merge, OUT/manifest.json), so the step
#      really runs again; everything else B holds is whatever the earlier kills left.
#   3. a resume run; B must equal A byte for byte and verify.
# The test fails if B differs, a kill left a half-written file published, or, with KILLS >= 20,
# some step was never hit. It prints the kills per step.
# How the test sees a step start without polling gaps: B runs with TBV_BIN_DIR pointing at a
# folder of wrappers, one per step, each of which touches a mark file and then execs the real
# binary (same process, same group), so the killed process is the real tbv-<stage>. The
# reference run uses the real binaries directly.
# Usage: kill_anywhere_test.sh BUILD_DIR [WORK_DIR]   (KILLS=N, SEED=N, SIM_SECONDS=N)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: kill_anywhere_test.sh BUILD_DIR [WORK_DIR]}" && pwd)
work=${2:-$build/test-scratch/kill_anywhere_test}
kills=${KILLS:-3}
bin="$build/bin"
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
trap 'echo "FAIL: kill_anywhere_test.sh stopped at line $LINENO (exit $?): $BASH_COMMAND"' ERR
source "$repo/tests/e2e/corpus_lib.sh"  # check, same_corpus, simulate_corpus_inputs

simulate_corpus_inputs
logs=("$log1" "$log2")
read -r -a log_stages <<< "$(make --no-print-directory -s print-log-stages BUILD="$build")"
# The order the kills cycle through: the short form (3 kills) covers a BEV stage, the shard step
# and the merge; every further kill continues the cycle.
order=(ortho shard manifest ingest groundmesh rasterize perturb egoview)
check "the kill cycle covers every per-log stage of the Makefile (${log_stages[*]}) and the merge" \
  test "$(printf '%s\n' "${log_stages[@]}" manifest | sort | xargs)" = "$(printf '%s\n' "${order[@]}" | sort | xargs)"

# 1. the reference run
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/logs" OUT="$work/A" CONFIG="$work/config.yaml" -j2 \
  > "$work/run_a.txt" 2>&1 || { cat "$work/run_a.txt"; echo "FAIL: reference corpus run"; exit 1; }
check "the reference corpus verifies" python3 scripts/verify_corpus.py "$work/A" --quiet

# The after-kill check sees what a kill could leave: a stage output cut short, a file its record
# does not list, a torn stamp, a shard cut short (each on a fresh copy of A).
cut_half() { head -c "$(( $(stat -c %s "$1") / 2 ))" "$1" > "$1.cut" && mv "$1.cut" "$1"; }
torn_is_found() {  # torn_is_found WHAT COMMAND...: COMMAND damages the copy $work/T
  local what=$1; shift
  rm -rf "$work/T"; cp -r "$work/A" "$work/T"
  "$@"
  if python3 tests/e2e/check_published.py "$work/T" > "$work/torn.txt" 2>&1; then echo "  not found: $what"; return 1; fi
  echo "  found: $what: $(grep -m1 ERROR "$work/torn.txt")"
}
torn_cases() {
  local T="$work/T/$log1"
  torn_is_found "an ortho frame image cut short" eval 'cut_half "$(ls "$T"/ortho/*.sensor.jpg | head -n 1)"' &&
    torn_is_found "a file the rasterize record does not list" touch "$T/rasterize/extra.png" &&
    torn_is_found "a torn ortho stamp" eval 'head -n 1 "$T/.tbv/ortho.stamp" > "$T/x" && mv "$T/x" "$T/.tbv/ortho.stamp"' &&
    torn_is_found "a shard cut short" eval 'cut_half "$(ls "$work"/T/shards/*.tar | head -n 1)"'
}
check "check_published.py finds a torn stage output, an unlisted file, a torn stamp, a torn shard" torn_cases
rm -rf "$work/T"

# How long each step takes (ms), which scales the random wait after it starts: per-log stages
# from run-stage.sh's "ok (X s)" lines (the shortest log), the merge from a timed run of it.
declare -A step_ms
for s in "${log_stages[@]}"; do
  step_ms[$s]=$(grep -E "^\[corpus\] [^ ]+ $s: ok \(" "$work/run_a.txt" | sed -E 's/.*ok \(([0-9.]+) s\)/\1/' |
    awk 'NR == 1 || $1 < m { m = $1 } END { printf "%d", m * 1000 }')
done
start_ns=$(date +%s%N)
printf '%s\n' "$work/logs/$log1" "$work/logs/$log2" | "$bin/tbv-manifest" --config "$work/config.yaml" --out "$work/A" -q --log-list - > /dev/null
step_ms[manifest]=$(( ($(date +%s%N) - start_ns) / 1000000 ))
for s in "${order[@]}"; do [[ ${step_ms[$s]} -ge 2 ]] || step_ms[$s]=2; done

# The wrappers: a mark file per started step process, then the real binary in the same process.
mkdir -p "$work/bin" "$work/marks"
for s in "${order[@]}"; do
  cat > "$work/bin/tbv-$s" <<EOF
#!/usr/bin/env bash
case " \$* " in *" --print-"*) ;; *) [[ -z "\${TBV_KILL_MARKS:-}" ]] || : > "\$TBV_KILL_MARKS/$s.\$\$" ;; esac
exec "$bin/tbv-$s" "\$@"
EOF
  chmod +x "$work/bin/tbv-$s"
done
corpus_b() {  # make corpus on B through the wrappers
  TBV_BIN_DIR="$work/bin" make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/logs" \
    OUT="$work/B" CONFIG="$work/config.yaml" -j2 "$@"
}

prepare() {  # prepare STEP: make sure STEP has something to do in the next run
  local step=$1 l done_all=1
  if [[ $step == manifest ]]; then
    rm -f "$work/B/manifest.json"
    return
  fi
  for l in "${logs[@]}"; do
    [[ -f "$work/B/$l/.tbv/$step.stamp" && -f "$work/B/$l/$step/record.json" ]] || done_all=0
  done
  if [[ $done_all -eq 1 ]]; then
    for l in "${logs[@]}"; do rm -rf "${work:?}/B/$l/$step" "$work/B/$l/.tbv/$step.stamp"; done
  fi
}

# 2. the kills
declare -A hits aimed
for s in "${order[@]}"; do hits[$s]=0; aimed[$s]=0; done
total=0; misses=0; bad_states=0
RANDOM=${SEED:-16}
printf '%-4s %-10s %-9s %8s %-6s %s\n' kill target 'wait (of' 'step ms)' result "tbv-* processes alive at the kill" > "$work/kills.txt"
for i in $(seq 0 $((kills - 1))); do
  target=${order[$((i % ${#order[@]}))]}
  for try in 1 2 3 4 5 6; do
    prepare "$target"
    rm -f "$work/marks/"*
    TBV_KILL_MARKS="$work/marks" setsid bash -c "$(declare -f corpus_b); work='$work' build='$build'; corpus_b" \
      > "$work/kill_run.txt" 2>&1 &
    pid=$!
    # Wait for the target step's first process (or for make to end without one).
    while ! compgen -G "$work/marks/$target.*" > /dev/null && kill -0 "$pid" 2> /dev/null; do sleep 0.002; done
    if ! compgen -G "$work/marks/$target.*" > /dev/null; then
      wait "$pid" || true
      echo "  kill slot $i: $target did not run (try $try); output:"; tail -n 5 "$work/kill_run.txt" | sed 's/^/    /'
      continue
    fi
    permille=$(( RANDOM % 700 ))
    wait_ms=$(( step_ms[$target] * permille / 1000 ))
    sleep "$(awk -v ms="$wait_ms" 'BEGIN { printf "%.3f", ms / 1000 }')"
    kill -STOP -- "-$pid" 2> /dev/null || true
    alive=$(ps -o args= -s "$pid" 2> /dev/null | awk '$0 !~ /--print-/ { n = $1; sub(".*/", "", n); if (n ~ /^tbv-/) print n }' | sort -u | xargs || true)
    kill -KILL -- "-$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
    total=$((total + 1)); aimed[$target]=$((aimed[$target] + 1))
    if [[ " $alive " == *" tbv-$target "* ]]; then result=hit; hits[$target]=$((hits[$target] + 1)); else result=miss; misses=$((misses + 1)); fi
    printf '%-4s %-10s %6s ms %8s %-6s %s\n' "$total" "$target" "$wait_ms" "${step_ms[$target]}" "$result" "${alive:--}" >> "$work/kills.txt"
    if ! python3 tests/e2e/check_published.py "$work/B" > "$work/published.txt" 2>&1; then
      bad_states=$((bad_states + 1))
      echo "  after kill $total ($target, ${wait_ms} ms): something half-written is published:"
      sed 's/^/    /' "$work/published.txt" | head -n 20
    fi
    [[ $result == hit ]] && break
  done
done
echo "kills (the wait after the step's start, the step's time in the reference run; the tbv-* alive at the kill):"
sed 's/^/  /' "$work/kills.txt"
echo "kills per step (hit: a process of the step was alive at the kill):"
printf '  %-10s %5s %5s\n' step kills hits
missing=()
for s in "${order[@]}"; do
  printf '  %-10s %5d %5d\n' "$s" "${aimed[$s]}" "${hits[$s]}"
  [[ ${hits[$s]} -gt 0 ]] || missing+=("$s")
done
printf '  %-10s %5d %5d   (%d miss(es), retried)\n' total "$total" "$((total - misses))" "$misses"
check "after each of the $total kill(s) nothing half-written was published" test "$bad_states" -eq 0
if [[ $kills -ge 20 ]]; then
  check "at least 20 kills ($total) and every step hit (never hit: ${missing[*]:-none})" \
    test "$total" -ge 20 -a "${#missing[@]}" -eq 0
fi

# 3. resume
corpus_b > "$work/run_b.txt" 2>&1 || { echo "  resume run failed:"; tail -n 20 "$work/run_b.txt" | sed 's/^/    /'; }
check "after $total kill(s) and a resume the corpus is byte-identical to the uninterrupted one" same_corpus "$work/A" "$work/B"
check "the resumed corpus verifies, with no unlisted shard left" python3 scripts/verify_corpus.py "$work/B" --quiet
check "and nothing beside it is half-written" python3 tests/e2e/check_published.py "$work/B"

echo "$pass passed, $failures failed"
trap - ERR
[[ $failures -eq 0 ]]
