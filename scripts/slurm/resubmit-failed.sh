#!/usr/bin/env bash
# Resubmits the failed tasks of a scripts/slurm/submit.sh run, and a new shard job after them.
#
#   scripts/slurm/resubmit-failed.sh --out OUT [--max-parallel N] [--dry-run]
#
# Reads OUT/slurm/jobs.json. For every log, the latest array that covered it decides its state,
# taken from `scontrol -o show job <array id>` (sacct is useless without slurmdbd and exits 0);
# when slurmctld has forgotten a task (after MinJobAge) the jobcomp log (JobCompLoc of
# `scontrol show config`, jobcomp/filetxt) is read, and last the status file task.sh wrote.
# Tasks in FAILED, CANCELLED, TIMEOUT, NODE_FAIL, OUT_OF_MEMORY, BOOT_FAIL, DEADLINE or PREEMPTED
# (or with no record at all) are resubmitted as `sbatch --array=1,5,9` with their array's
# offset. A still pending shard job is cancelled, and a new one is submitted with
# afterok on the new arrays plus any array still queued (finished tasks are done already). When no
# task failed but the shard job itself failed, only the shard job is submitted again.
# jobs.json is updated (new arrays get attempt = previous + 1 and retry_of = old id).
#
# Exit 0 when something was resubmitted or nothing needed it; the job ids are printed.
# TBV_LOG_CMD / TBV_SHARD_CMD, when set, replace the commands recorded in jobs.json.
set -euo pipefail

script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=common.sh
source "$script_dir/common.sh"

say() { echo "resubmit-failed.sh: $*" >&2; }
die() { say "error: $*"; exit 1; }
usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; }

out="" dry_run=0 max_parallel_override=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out=${2:?--out needs a value}; shift 2 ;;
    --max-parallel) max_parallel_override=${2:?--max-parallel needs a value}; shift 2 ;;
    --dry-run) dry_run=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; die "unknown argument '$1'" ;;
  esac
done
[[ -n "$out" ]] || { usage >&2; die "--out is required"; }
out=$(realpath -m -- "$out")
jobs_file=$out/slurm/jobs.json
[[ -f "$jobs_file" ]] || die "$jobs_file not found (was submit.sh run with --out $out?)"

readonly failed_states=" FAILED CANCELLED TIMEOUT NODE_FAIL OUT_OF_MEMORY BOOT_FAIL DEADLINE PREEMPTED "
readonly done_state=COMPLETED

# --- jobs.json -> shell variables (python3 does the JSON; shlex.quote makes safe shell words)

load_jobs_json() {
  python3 - "$jobs_file" <<'PY'
import json, shlex, sys
d = json.load(open(sys.argv[1]))
q = shlex.quote
def words(items): return " ".join(q(str(x)) for x in items)
print(f"config={q(d['config'])}; logs_file={q(d['logs_file'])}; max_parallel={int(d['max_parallel'])}")
print(f"shard_job_id={q(str(d['shard_job_id']))}")
print(f"sbatch_options=({words(d['sbatch_options'])})")
print(f"recorded_log_cmd=({words(d['log_cmd'])})")
print(f"recorded_shard_cmd=({words(d['shard_cmd'])})")
def expand(spec):
    for part in spec.split(","):
        lo, _, hi = part.partition("-")
        yield from range(int(lo), int(hi or lo) + 1)
owner = {}  # (offset, index) -> job id of the latest array that ran it
for a in sorted(d["arrays"], key=lambda a: a["attempt"]):
    for i in expand(a["indices"]):
        owner[(a["offset"], i)] = a["job_id"]
print("owners=(" + words(f"{o}:{i}:{j}" for (o, i), j in sorted(owner.items())) + ")")
PY
}

# --- task states

expand_indices() {  # "1,3-5%2" or "[1,3-5]" -> 1 3 4 5
  local spec=${1%%%*} part
  spec=${spec#[}
  spec=${spec%]}
  for part in ${spec//,/ }; do
    if [[ "$part" == *-* ]]; then seq "${part%-*}" "${part#*-}"; else echo "$part"; fi
  done
}

compress_indices() {  # sorted numbers on stdin -> "1,3-5"
  awk 'NR == 1 { lo = hi = $1; next }
       $1 == hi + 1 { hi = $1; next }
       { printf "%s%s,", lo, (hi > lo ? "-" hi : ""); lo = hi = $1 }
       END { if (NR) printf "%s%s\n", lo, (hi > lo ? "-" hi : "") }'
}

field() {  # KEY LINE -> value of KEY=value in a "K=V K=V" line
  local rest=" $2"
  [[ "$rest" == *" $1="* ]] || return 0
  rest=${rest#* "$1"=}
  echo "${rest%% *}"
}

jobcomp_file() {
  [[ -n "${jobcomp_path+set}" ]] || jobcomp_path=$(scontrol show config 2>/dev/null |
    awk -F= '/^JobCompLoc[[:space:]]*=/ { gsub(/^[[:space:]]+|[[:space:]]+$/, "", $2); print $2 }')
  echo "$jobcomp_path"
}

# Fills the global associative array state_of["JOB:INDEX"] for array job $1: the jobcomp log
# first, then the status files, then slurmctld (the freshest) overrides both.
read_array_states() {
  local job=$1 line index file
  file=$(jobcomp_file)
  if [[ -n "$file" && -r "$file" ]]; then
    while IFS= read -r line; do
      for index in $(expand_indices "$(field ArrayTaskId "$line")"); do
        state_of[$job:$index]=$(field JobState "$line")
      done
    done < <(grep -F " ArrayJobId=$job " "$file" || true)
  fi
  for file in "$out"/slurm/status/*.rc; do
    [[ -e "$file" ]] || continue
    line=$(cat "$file")
    [[ "$(field job "$line")" == "$job" ]] || continue
    index=$(field task "$line")
    [[ -z "${state_of[$job:$index]:-}" ]] || continue
    if [[ "$(field rc "$line")" == 0 ]]; then state_of[$job:$index]=$done_state; else state_of[$job:$index]=FAILED; fi
  done
  while IFS= read -r line; do
    [[ "$(field ArrayJobId "$line")" == "$job" ]] || continue
    for index in $(expand_indices "$(field ArrayTaskId "$line")"); do
      state_of[$job:$index]=$(field JobState "$line")
    done
  done < <(scontrol -o show job "$job" 2>/dev/null || true)
  states_read_for[$job]=1
}

single_job_state() {  # JOB_ID -> state from slurmctld, the jobcomp log, shard.rc, or UNKNOWN
  local job=$1 line state="" file
  line=$(scontrol -o show job "$job" 2>/dev/null | head -n1 || true)
  state=$(field JobState "$line")
  file=$(jobcomp_file)
  if [[ -z "$state" && -n "$file" && -r "$file" ]]; then
    state=$(field JobState "$(grep -E "^JobId=$job " "$file" | tail -n1 || true)")
  fi
  if [[ -z "$state" && -r "$out/slurm/status/shard.rc" ]]; then
    line=$(cat "$out/slurm/status/shard.rc")
    if [[ "$(field job "$line")" == "$job" ]]; then
      state=$([[ "$(field rc "$line")" == 0 ]] && echo "$done_state" || echo FAILED)
    fi
  fi
  echo "${state:-UNKNOWN}"
}


# --- main

exec 9>"$out/slurm/.resubmit.lock"
flock -n 9 || die "another resubmit-failed.sh is running for $out"

# Set by load_jobs_json:
config="" logs_file="" max_parallel="" shard_job_id="" owners=() sbatch_options=()
recorded_log_cmd=() recorded_shard_cmd=()
loaded=$(load_jobs_json) || die "could not read $jobs_file"
eval "$loaded"
max_parallel=${max_parallel_override:-$max_parallel}
[[ "$max_parallel" =~ ^[1-9][0-9]*$ ]] || die "--max-parallel must be a positive integer"
log_cmd=("${recorded_log_cmd[@]}")
shard_cmd=("${recorded_shard_cmd[@]}")
if [[ -n "${TBV_LOG_CMD:-}" ]]; then
  eval "log_cmd=($TBV_LOG_CMD)" || die "TBV_LOG_CMD is not a valid shell word list: $TBV_LOG_CMD"
fi
if [[ -n "${TBV_SHARD_CMD:-}" ]]; then
  eval "shard_cmd=($TBV_SHARD_CMD)" || die "TBV_SHARD_CMD is not a valid shell word list: $TBV_SHARD_CMD"
fi

declare -A state_of=() states_read_for=() retry_by_offset=() retry_of=() active_arrays=()
counts_done=0 counts_failed=0 counts_active=0
for entry in "${owners[@]}"; do
  IFS=: read -r offset index job <<<"$entry"
  [[ -n "${states_read_for[$job]:-}" ]] || read_array_states "$job"
  state=${state_of[$job:$index]:-UNKNOWN}
  if [[ "$state" == "$done_state" ]]; then
    counts_done=$((counts_done + 1))
  elif [[ "$failed_states" == *" $state "* || "$state" == UNKNOWN ]]; then
    [[ "$state" != UNKNOWN ]] || say "warning: no record of task ${job}_$index (log $((offset + index))); resubmitting it"
    counts_failed=$((counts_failed + 1))
    retry_by_offset[$offset]+="$index "
    retry_of[$offset]+="$job "
  else
    counts_active=$((counts_active + 1))   # PENDING, RUNNING, COMPLETING, REQUEUED, SUSPENDED...
    active_arrays[$job]=1
  fi
done
say "tasks: $counts_done completed, $counts_failed to resubmit, $counts_active still queued"

shard_state=$(single_job_state "$shard_job_id")
if [[ $counts_failed -eq 0 ]]; then
  if [[ "$failed_states" != *" $shard_state "* && "$shard_state" != UNKNOWN ]]; then
    say "nothing to resubmit (shard job $shard_job_id is $shard_state)"
    exit 0
  fi
  say "no task failed, but shard job $shard_job_id is $shard_state; submitting the shard job again"
fi

common=(--chdir="$out" --open-mode=append "${sbatch_options[@]}")
new_records="" new_ids=()
for offset in $(printf '%s\n' "${!retry_by_offset[@]}" | sort -n); do
  spec=$(tr ' ' '\n' <<<"${retry_by_offset[$offset]}" | sed '/^$/d' | sort -n | compress_indices)
  old_ids=$(tr ' ' '\n' <<<"${retry_of[$offset]}" | sed '/^$/d' | sort -un | paste -sd, -)
  log_array_args "$offset" "$spec" "$logs_file"
  if [[ $dry_run -eq 1 ]]; then
    print_command sbatch --parsable "${args[@]}"
    new_ids+=("NEW_ARRAY_AT_$offset")
    continue
  fi
  id=$(submit "${args[@]}") || die "sbatch failed for offset $offset (already submitted: ${new_ids[*]:-none})"
  new_ids+=("$id")
  new_records+="$id $offset $spec $old_ids"$'\n'
  echo "array $id offset $offset indices $spec (retry of $old_ids)"
done

dependency_ids=("${new_ids[@]}" "${!active_arrays[@]}")
shard_args=("${common[@]}" --job-name=tbv-shard --kill-on-invalid-dep=yes
            --output="$out/slurm/shard_%j.out")
if [[ ${#dependency_ids[@]} -gt 0 ]]; then
  shard_args+=(--dependency="afterok:$(IFS=:; echo "${dependency_ids[*]}")")
fi
shard_args+=("$script_dir/task.sh" --shard --list "$logs_file" --out "$out" --config "$config" -- "${shard_cmd[@]}")

if [[ $dry_run -eq 1 ]]; then
  [[ "$shard_state" != PENDING ]] || print_command scancel "$shard_job_id"
  print_command sbatch --parsable "${shard_args[@]}"
  say "dry run: nothing submitted"
  exit 0
fi

if [[ "$shard_state" == PENDING ]]; then
  scancel "$shard_job_id" || say "warning: could not cancel the old shard job $shard_job_id"
fi
shard_id=$(submit "${shard_args[@]}") || die "sbatch failed for the shard job (new arrays: ${new_ids[*]:-none}; jobs.json not updated)"
echo "shard $shard_id"

python3 - "$jobs_file" "$shard_id" "$new_records" <<'PY'
import datetime, json, os, sys
path, shard, records = sys.argv[1:4]
d = json.load(open(path))
now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
for line in records.split("\n"):
    if not line.strip():
        continue
    job_id, offset, spec, old = line.split()
    previous = [a for a in d["arrays"] if a["offset"] == int(offset)]
    d["arrays"].append({"job_id": job_id, "offset": int(offset), "size": previous[0]["size"],
                        "indices": spec, "attempt": max(a["attempt"] for a in previous) + 1,
                        "retry_of": old.split(","), "submitted_at": now})
d["shard_job_id"] = shard
d["shard_history"].append({"job_id": shard, "submitted_at": now})
tmp = path + ".tmp"
with open(tmp, "w") as f:
    json.dump(d, f, indent=2)
    f.write("\n")
    f.flush()
    os.fsync(f.fileno())
os.replace(tmp, path)
PY
say "jobs.json updated"
