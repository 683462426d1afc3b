#!/usr/bin/env bash
# Stops the private Slurm cluster that start-local-slurm.sh started in DIR:
#
#   tests/slurm/stop-local-slurm.sh [--purge] [DIR]
#
#   DIR      default $SLURM_LOCAL_DIR, else /tmp/tbv-slurm-$UID
#   --purge  also delete DIR (by default its logs stay in DIR/log for inspection)
#
# Order: cancel every job, slurmd, leftover slurmstepd (they double-fork away from slurmd) with
# their descendants, slurmctld, munged. A recorded PID is signalled only while /proc/PID/cmdline
# still names DIR (so a reused PID is never hit): SIGTERM, a wait, then SIGKILL. A stopped or
# missing cluster is not an error.
set -euo pipefail

readonly marker_name=.tbv-local-slurm
readonly term_grace_seconds=6   # slurmd's KillWait is 5 s

say() { echo "stop-local-slurm: $*" >&2; }

purge=0
dir=""
for arg in "$@"; do
  case "$arg" in
    --purge) purge=1 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) say "error: unknown option '$arg'"; exit 2 ;;
    *) dir=$arg ;;
  esac
done
dir=${dir:-${SLURM_LOCAL_DIR:-/tmp/tbv-slurm-$(id -u)}}
dir=$(realpath -m -- "$dir")
conf=$dir/etc/slurm.conf

if [[ ! -e "$dir" ]]; then
  say "nothing to stop in $dir"
  exit 0
fi
if [[ ! -e "$dir/$marker_name" ]]; then
  say "error: '$dir' was not created by start-local-slurm.sh; not touching it"
  exit 1
fi

process_state() { awk '{print $3}' "/proc/$1/stat" 2>/dev/null || true; }

is_running() {  # PID -> 0 while the process exists and is not a zombie
  local state
  state=$(process_state "$1")
  [[ -n "$state" && "$state" != Z ]]
}

cmdline_names_dir() {
  local cmdline
  cmdline=$(tr '\0' ' ' 2>/dev/null <"/proc/$1/cmdline") || return 1
  [[ "$cmdline" == *"$dir/"* ]]
}

environ_names_conf() {
  tr '\0' '\n' 2>/dev/null <"/proc/$1/environ" | grep -qxF "SLURM_CONF=$conf"
}

wait_gone() {  # SECONDS PID... -> 0 when all are gone in time
  local deadline=$((SECONDS + $1)) pid alive
  shift
  while :; do
    alive=0
    for pid in "$@"; do is_running "$pid" && alive=1; done
    [[ $alive -eq 1 ]] || return 0
    (( SECONDS < deadline )) || return 1
    sleep 0.1
  done
}

terminate() {  # PID... : SIGTERM, grace period, SIGKILL
  [[ $# -gt 0 ]] || return 0
  kill -TERM "$@" 2>/dev/null || true
  if ! wait_gone "$term_grace_seconds" "$@"; then
    say "sending SIGKILL to $*"
    kill -KILL "$@" 2>/dev/null || true
    wait_gone 5 "$@" || say "warning: still running after SIGKILL: $*"
  fi
}

stop_recorded_daemon() {  # NAME
  local pid
  pid=$(cat "$dir/run/tbv-$1.pid" 2>/dev/null || true)
  [[ "$pid" =~ ^[0-9]+$ ]] || return 0
  if is_running "$pid" && cmdline_names_dir "$pid"; then
    terminate "$pid"
  fi
  rm -f "$dir/run/tbv-$1.pid"
}

descendants_of() {  # PID... -> every descendant, one per line
  local -A children=()
  local pid ppid queue=("$@")
  while read -r pid ppid; do children[$ppid]+="$pid "; done < <(
    for stat in /proc/[0-9]*/stat; do
      # Field 2 (comm) may contain spaces; the PPID is the second field after its closing ')'.
      sed -n 's/^\([0-9]*\) (.*) [A-Za-z] \([0-9]*\) .*/\1 \2/p' "$stat" 2>/dev/null
    done)
  while [[ ${#queue[@]} -gt 0 ]]; do
    pid=${queue[0]}
    queue=("${queue[@]:1}")
    for child in ${children[$pid]:-}; do
      echo "$child"
      queue+=("$child")
    done
  done
}

own_ancestry() {  # this script and its ancestors must survive a stop run from inside a job
  local pid=$$
  while [[ "$pid" -gt 1 ]]; do
    echo "$pid"
    pid=$(sed -n 's/^[0-9]* (.*) [A-Za-z] \([0-9]*\) .*/\1/p' "/proc/$pid/stat" 2>/dev/null || echo 1)
  done
}

stop_leftover_steps() {
  local pid steps=() victims=() spare
  for pid in $(pgrep -x slurmstepd || true); do
    environ_names_conf "$pid" && steps+=("$pid")
  done
  [[ ${#steps[@]} -gt 0 ]] || return 0
  spare=" $(own_ancestry | tr '\n' ' ') "
  for pid in "${steps[@]}" $(descendants_of "${steps[@]}"); do
    [[ "$spare" == *" $pid "* ]] || victims+=("$pid")
  done
  say "stopping leftover slurmstepd and job processes: ${victims[*]}"
  terminate "${victims[@]}"
}

cancel_all_jobs() {
  local ctld_pid jobs
  ctld_pid=$(cat "$dir/run/tbv-slurmctld.pid" 2>/dev/null || true)
  [[ "$ctld_pid" =~ ^[0-9]+$ ]] && is_running "$ctld_pid" && cmdline_names_dir "$ctld_pid" || return 0
  jobs=$(SLURM_CONF=$conf timeout 10 squeue -h -o %A 2>/dev/null | sort -u || true)
  [[ -n "$jobs" ]] || return 0
  # shellcheck disable=SC2086  # one job id per word
  SLURM_CONF=$conf timeout 10 scancel $jobs 2>/dev/null || true
  # Only a live slurmd can end the jobs (SIGTERM, KillWait, SIGKILL); without it, go on at once.
  local slurmd_pid
  slurmd_pid=$(cat "$dir/run/tbv-slurmd.pid" 2>/dev/null || true)
  [[ "$slurmd_pid" =~ ^[0-9]+$ ]] && is_running "$slurmd_pid" && cmdline_names_dir "$slurmd_pid" || return 0
  local deadline=$((SECONDS + term_grace_seconds + 2))
  while (( SECONDS < deadline )); do
    [[ -z "$(SLURM_CONF=$conf timeout 5 squeue -h -o %A 2>/dev/null || true)" ]] && return 0
    sleep 0.2
  done
  say "warning: jobs still listed after scancel; killing their processes directly"
}

stop_stragglers() {  # anything else whose cmdline names DIR (e.g. slurmscriptd)
  local pid victims=()
  for pid in $(pgrep -f -- "$dir/" || true); do
    if [[ "$pid" == "$$" ]] || ! is_running "$pid"; then continue; fi
    case "$(cat "/proc/$pid/comm" 2>/dev/null)" in
      munged|slurmctld|slurmd|slurmstepd|slurmscriptd) victims+=("$pid") ;;
    esac
  done
  [[ ${#victims[@]} -eq 0 ]] || { say "stopping stragglers: ${victims[*]}"; terminate "${victims[@]}"; }
}

started=$SECONDS
cancel_all_jobs
stop_recorded_daemon slurmd
stop_leftover_steps
stop_recorded_daemon slurmctld
stop_recorded_daemon munged
stop_stragglers
if [[ $purge -eq 1 ]]; then
  rm -rf -- "$dir"
  rm -f -- "$dir.lock"
  say "stopped and removed $dir ($((SECONDS - started))s)"
else
  say "stopped cluster in $dir ($((SECONDS - started))s); logs in $dir/log"
fi
