#!/usr/bin/env bash
# shellcheck disable=SC2317  # functions below run from the EXIT trap
# Integration test of scripts/slurm/* against a real single-node Slurm started for the test.
#
#   tests/slurm/slurm_array_test.sh
#
# Six fake logs (dataset root with train/val/test), MaxArraySize=4 so they are split into two
# arrays of three, trivial per-log and shard commands (TBV_LOG_CMD / TBV_SHARD_CMD). One log fails
# on its first attempt only. Checks: the split and jobs.json, every task's state in scontrol, the
# shard job cancelled by --kill-on-invalid-dep without running, resubmit-failed.sh resubmitting
# exactly the failed index with its offset, the shard job running afterwards, and no daemon left
# after the stop. Prints PASS/FAIL per check; exit 0 only if all pass, 77 (skip) when Slurm cannot
# be installed (not root and packages missing).
set -uo pipefail

script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo_root=$(cd "$script_dir/../.." && pwd)
slurm_scripts=$repo_root/scripts/slurm
readonly wait_timeout_seconds=40
readonly failing_log=log_e   # fails on the first attempt only

passes=0 failures=0
pass() { echo "PASS: $*"; passes=$((passes + 1)); }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
check() {  # DESCRIPTION COMMAND... : PASS when the command succeeds
  local description=$1
  shift
  if "$@"; then pass "$description"; else fail "$description"; fi
}
finish() { exit 0; }   # the EXIT trap stops the cluster, counts and sets the exit status

if [[ $(id -u) -ne 0 ]] && ! "$repo_root/scripts/install-deps.sh" --slurm --check >/dev/null 2>&1; then
  echo "SKIP: Slurm packages are missing and installing them needs root"
  exit 77
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/tbv-slurm-test.XXXXXX")
cluster_dir=/tmp/tbvst-$$   # short: Unix socket paths live below it
out=$work/out
started=$SECONDS

cleanup() {
  bash "$script_dir/stop-local-slurm.sh" "$cluster_dir" 2>/dev/null || true
  local left
  left=$(pgrep -f -- "$cluster_dir/" | while read -r pid; do
    [[ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" =~ ^[^Z]$ ]] && echo "$pid"
  done | tr '\n' ' ')
  if [[ -z "$left" ]]; then
    pass "no daemon or job process of $cluster_dir left running after stop"
  else
    fail "processes left running after stop: $left"
    ps -o pid,args -p "$(tr ' ' , <<<"${left% }")" || true
  fi
  echo "== $passes passed, $failures failed, total $((SECONDS - started))s"
  local rc=0
  [[ $failures -eq 0 && $passes -gt 0 ]] || rc=1
  if [[ $rc -eq 0 ]]; then
    rm -rf -- "$work" "$cluster_dir" "$cluster_dir.lock"
  else
    echo "kept for inspection: $work (test data) and $cluster_dir/log (daemon logs)"
    rm -f -- "$cluster_dir.lock"
  fi
  exit "$rc"
}
trap cleanup EXIT

# --- fixtures: a dataset root, a config, and the two fake commands

make_fixtures() {
  local log
  for log in train/log_a train/log_b train/log_c val/log_d val/log_e test/log_f; do
    mkdir -p "$work/dataset/$log/calibration"  # what scripts/list-logs.sh recognises as a log
  done
  echo "# test config" >"$work/config.yaml"
  mkdir -p "$work/bin"
  # The per-log stand-in: LOG=... OUT=... CONFIG=... like `make log`; marks OUT/<log_id>.done.
  cat >"$work/bin/fake-log" <<EOF
#!/usr/bin/env bash
for arg; do case \$arg in LOG=*) log=\${arg#LOG=} ;; OUT=*) out=\${arg#OUT=} ;; CONFIG=*) config=\${arg#CONFIG=} ;; esac; done
[[ -d "\$log" && -f "\$config" ]] || exit 9
id=\$(basename "\$log")
if [[ "\$id" == $failing_log && ! -e "\$out/\$id.failed-once" ]]; then
  touch "\$out/\$id.failed-once"
  echo "simulated infrastructure failure for \$id" >&2
  exit 3
fi
echo "\$SLURM_ARRAY_JOB_ID \$SLURM_ARRAY_TASK_ID" >"\$out/\$id.done"
EOF
  # The shard stand-in: LOGS=<list> OUT=...; fails unless every listed log is done.
  cat >"$work/bin/fake-shard" <<'EOF'
#!/usr/bin/env bash
for arg; do case $arg in LOGS=*) logs=${arg#LOGS=} ;; OUT=*) out=${arg#OUT=} ;; esac; done
touch "$out/shard.ran.$SLURM_JOB_ID"
while read -r log; do [[ -e "$out/$(basename "$log").done" ]] || exit 4; done <"$logs"
wc -l <"$logs" >"$out/shard.done"
EOF
  chmod +x "$work/bin/fake-log" "$work/bin/fake-shard"
}

# --- helpers on the live cluster

wait_for_jobs() {  # JOB_ID... : until squeue lists none of them
  local ids deadline=$((SECONDS + wait_timeout_seconds))
  ids=$(IFS=,; echo "$*")
  while [[ -n "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ]]; do
    if (( SECONDS >= deadline )); then
      squeue
      return 1
    fi
    sleep 0.3
  done
}

task_states() {  # ARRAY_JOB_ID -> "index STATE EXIT" lines, sorted by index
  scontrol -o show job "$1" | awk '{
    for (i = 1; i <= NF; i++) { split($i, kv, "="); f[kv[1]] = substr($i, length(kv[1]) + 2) }
    print f["ArrayTaskId"], f["JobState"], f["ExitCode"] }' | sort -n
}

job_field() {  # JOB_ID KEY
  scontrol -o show job "$1" | head -n1 | tr ' ' '\n' | sed -n "s/^$2=//p"
}

json() {  # PYTHON_EXPRESSION on d = jobs.json
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($1)" "$out/slurm/jobs.json"
}

# --- the test

make_fixtures
export SLURM_LOCAL_EXTRA_CONF="MaxArraySize=4"
export TBV_LOG_CMD="$work/bin/fake-log" TBV_SHARD_CMD="$work/bin/fake-shard"

t0=$SECONDS
if ! env_lines=$(bash "$script_dir/start-local-slurm.sh" --install "$cluster_dir"); then
  fail "start-local-slurm.sh --install $cluster_dir"
  finish
fi
eval "$env_lines"
pass "cluster started in $((SECONDS - t0))s"
check "SLURM_CONF points into the cluster dir" test "$SLURM_CONF" = "$cluster_dir/etc/slurm.conf"
check "node is idle" test "$(sinfo -h -N -n "$SLURM_LOCAL_NODE" -o %T)" = idle
check "MaxArraySize=4 from SLURM_LOCAL_EXTRA_CONF" \
  test "$(scontrol show config | awk -F= '/^MaxArraySize/ { gsub(/ /, "", $2); print $2 }')" = 4
check "daemons listen on 127.0.0.1 only" \
  bash -c "! ss -ltnH | awk '{print \$4}' | grep -E ':($(sed -n 's/^Slurm\(ctld\|d\)Port=//p' "$SLURM_CONF" | paste -sd'|'))\$' | grep -vq '^127\.0\.0\.1:'"
check "a second start reuses the running cluster" \
  test "$(bash "$script_dir/start-local-slurm.sh" "$cluster_dir" 2>/dev/null)" = "$env_lines"

dry=$(bash "$slurm_scripts/submit.sh" --logs "$work/dataset" --out "$out" --config "$work/config.yaml" \
        --max-parallel 2 --dry-run 2>/dev/null)
check "dry run prints 2 array sbatch lines and 1 shard line" \
  test "$(grep -c -- '--array=0-2%2' <<<"$dry"),$(grep -c -- '--dependency=afterok:ARRAY_JOB_ID_0:ARRAY_JOB_ID_1' <<<"$dry")" = "2,1"
check "dry run submits and writes nothing" test -z "$(squeue -h)" -a ! -e "$out/slurm/jobs.json"

t0=$SECONDS
if ! submitted=$(bash "$slurm_scripts/submit.sh" --logs "$work/dataset" --out "$out" \
                   --config "$work/config.yaml" --max-parallel 2); then
  fail "submit.sh"
  finish
fi
echo "$submitted"
mapfile -t array_ids < <(awk '$1 == "array" {print $2}' <<<"$submitted")
shard_id=$(awk '$1 == "shard" {print $2}' <<<"$submitted")
check "submit printed 2 array ids and a shard id" test "${#array_ids[@]}" = 2 -a -n "$shard_id"
check "logs.txt lists the 6 logs, splits in train/val/test order" \
  test "$(xargs -n1 basename <"$out/slurm/logs.txt" | paste -sd,)" = "log_a,log_b,log_c,log_d,log_e,log_f"
check "jobs.json: offsets 0,3 sizes 3,3 and the shard id" \
  test "$(json '",".join("{}:{}:{}".format(a["job_id"], a["offset"], a["size"]) for a in d["arrays"]) + "/" + d["shard_job_id"]')" \
       = "${array_ids[0]}:0:3,${array_ids[1]}:3:3/$shard_id"
shard_held() {  # pending on afterok of our arrays only (parts may be fulfilled already), or cancelled
  local state dependency part
  state=$(job_field "$shard_id" JobState)
  [[ "$state" != CANCELLED ]] || return 0
  [[ "$state" == PENDING && "$(job_field "$shard_id" Reason)" == Dependency ]] || return 1
  dependency=$(job_field "$shard_id" Dependency)
  for part in ${dependency//,/ }; do
    [[ "$part" =~ ^afterok:(${array_ids[0]}|${array_ids[1]})_\*\((unfulfilled|failed)\)$ ]] || return 1
  done
}
check "shard job is held by afterok on the arrays" shard_held
check "first round finished within ${wait_timeout_seconds}s" wait_for_jobs "${array_ids[@]}" "$shard_id"
echo "   first round took $((SECONDS - t0))s"

check "array 1 (offset 0): tasks 0-2 COMPLETED" \
  test "$(task_states "${array_ids[0]}" | paste -sd,)" = "0 COMPLETED 0:0,1 COMPLETED 0:0,2 COMPLETED 0:0"
check "array 2 (offset 3): task 1 ($failing_log) FAILED with exit 3, others COMPLETED" \
  test "$(task_states "${array_ids[1]}" | paste -sd,)" = "0 COMPLETED 0:0,1 FAILED 3:0,2 COMPLETED 0:0"
check "shard job CANCELLED by --kill-on-invalid-dep (DependencyNeverSatisfied)" \
  test "$(job_field "$shard_id" JobState)/$(job_field "$shard_id" Reason)" = "CANCELLED/DependencyNeverSatisfied"
check "shard command did not run" bash -c "! compgen -G '$out/shard.ran.*' >/dev/null && test ! -e '$out/shard.done'"
check "5 logs done, $failing_log not" \
  test "$(cd "$out" && printf '%s\n' *.done | paste -sd,)" = "log_a.done,log_b.done,log_c.done,log_d.done,log_f.done"
check "jobcomp log holds the failed task (fallback source of resubmit-failed.sh)" \
  grep -qE "JobState=FAILED .* ArrayJobId=${array_ids[1]} ArrayTaskId=1 .*ExitCode=3:0" "$cluster_dir/log/jobcomp.log"

# resubmit-failed.sh must find the failed task also when slurmctld has forgotten the job (after
# MinJobAge): a scontrol shim hides `show job`, then also JobCompLoc (status files remain).
make_scontrol_shim() {  # DIR HIDE_JOBCOMP(0/1)
  mkdir -p "$1"
  cat >"$1/scontrol" <<EOF
#!/usr/bin/env bash
case " \$* " in *" show job "*) echo "slurm_load_jobs error: Invalid job id specified" >&2; exit 1 ;; esac
if [[ $2 == 1 ]]; then $(command -v scontrol) "\$@" | grep -v '^JobCompLoc'; else exec $(command -v scontrol) "\$@"; fi
EOF
  chmod +x "$1/scontrol"
}
make_scontrol_shim "$work/shim-jobcomp" 0
make_scontrol_shim "$work/shim-status" 1
expected_retry="--array=1%2 --output=$out/slurm/log_%A_%a.out $slurm_scripts/task.sh --list $out/slurm/logs.txt --offset 3 "
for source in jobcomp status; do
  dry=$(PATH="$work/shim-$source:$PATH" bash "$slurm_scripts/resubmit-failed.sh" --out "$out" --dry-run 2>/dev/null)
  check "resubmit dry run from the $source record alone retries index 1 at offset 3" \
    test "$(grep -c -F -- "$expected_retry" <<<"$dry"),$(grep -c -- '--array' <<<"$dry")" = "1,1"
done

t0=$SECONDS
if ! resubmitted=$(bash "$slurm_scripts/resubmit-failed.sh" --out "$out"); then
  fail "resubmit-failed.sh"
  finish
fi
echo "$resubmitted"
retry_id=$(awk '$1 == "array" {print $2}' <<<"$resubmitted")
new_shard_id=$(awk '$1 == "shard" {print $2}' <<<"$resubmitted")
check "resubmit: one array, offset 3, index 1 only" \
  test "$(awk '$1 == "array" {print $4, $6}' <<<"$resubmitted" | paste -sd,)" = "3 1"
check "resubmit: new shard job depends on the retry array only" \
  test "$(job_field "$new_shard_id" Dependency)" = "afterok:${retry_id}_*(unfulfilled)" -o \
       "$(job_field "$new_shard_id" JobState)" != PENDING
check "second round finished within ${wait_timeout_seconds}s" wait_for_jobs "$retry_id" "$new_shard_id"
echo "   second round took $((SECONDS - t0))s"
check "retry task COMPLETED" test "$(task_states "$retry_id" | paste -sd,)" = "1 COMPLETED 0:0"
check "$failing_log done by the retry array" test "$(cat "$out/$failing_log.done" 2>/dev/null)" = "$retry_id 1"
check "new shard job COMPLETED and saw 6 done logs" \
  test "$(job_field "$new_shard_id" JobState)/$(cat "$out/shard.done" 2>/dev/null)" = "COMPLETED/6"
check "jobs.json: retry is attempt 2 of ${array_ids[1]}, shard id and history updated" \
  test "$(json '"{}:{}:{}:{}:{}/{}/{}".format(*[d["arrays"][-1][k] for k in ("job_id","offset","size","indices","attempt")], d["arrays"][-1]["retry_of"][0], d["shard_job_id"]) + "/" + str(len(d["shard_history"]))')" \
       = "$retry_id:3:3:1:2/${array_ids[1]}/$new_shard_id/2"
check "a second resubmit finds nothing to do" \
  bash -c "test -z \"\$(bash '$slurm_scripts/resubmit-failed.sh' --out '$out' 2>/dev/null)\" && test -z \"\$(squeue -h)\""
finish
