#!/usr/bin/env bash
# Starts a private single-node Slurm cluster (munged + slurmctld + slurmd, 127.0.0.1 only) for
# integration tests, and prints the environment clients need, ready for eval:
#
#   eval "$(tests/slurm/start-local-slurm.sh [--install] [DIR])"
#   trap 'tests/slurm/stop-local-slurm.sh' EXIT
#
#   --install   first run scripts/install-deps.sh --slurm (needs root or sudo when packages are missing)
#   DIR         cluster directory (default /tmp/tbv-slurm-$UID); must be short because Unix socket
#               paths inside it are limited to 108 bytes
#
# Environment:
#   SLURM_LOCAL_EXTRA_CONF    extra slurm.conf lines (whitespace-separated KEY=VALUE words); a key
#                             given again overrides the default, e.g. 'MaxArraySize=4'
#   SLURM_LOCAL_START_TIMEOUT seconds to wait for the node to become idle (default 30)
#
# Idempotent: when DIR already holds a healthy cluster with the same settings it only prints the
# environment again. A dead, partial or differently configured cluster in DIR is stopped (by its
# recorded PIDs) and DIR is wiped and restarted. A non-empty DIR this script did not create is
# never touched. Only stdout carries the export lines; progress and errors go to stderr.
set -euo pipefail

script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo_root=$(cd "$script_dir/../.." && pwd)
readonly marker_name=.tbv-local-slurm
readonly first_port=16817
readonly max_dir_length=60

say() { echo "start-local-slurm: $*" >&2; }
die() { say "error: $*"; exit 1; }

install=0
dir=""
for arg in "$@"; do
  case "$arg" in
    --install) install=1 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option '$arg'" ;;
    *) [[ -z "$dir" ]] || die "only one DIR may be given"; dir=$arg ;;
  esac
done
dir=${dir:-/tmp/tbv-slurm-$(id -u)}
dir=$(realpath -m -- "$dir")

# munge's socket and slurmd's per-step sockets (spool/<node>_<job>.<step>) live under DIR.
if (( ${#dir} > max_dir_length )); then
  die "DIR '$dir' is ${#dir} characters; use at most $max_dir_length (Unix socket paths must stay < 108 bytes)"
fi
[[ "$dir" != *[[:space:]]* ]] || die "DIR '$dir' must not contain whitespace"

if [[ $install -eq 1 ]]; then
  "$repo_root/scripts/install-deps.sh" --slurm >&2
fi
for tool in munged munge unmunge slurmctld slurmd sinfo scontrol; do
  command -v "$tool" >/dev/null || die "'$tool' not found; run with --install (or scripts/install-deps.sh --slurm)"
done

node=$(hostname -s)
conf=$dir/etc/slurm.conf

# --- process helpers (shared idea with stop-local-slurm.sh: trust a PID only if it still names DIR)

pid_alive_in_dir() {  # PID -> 0 when the process exists, is no zombie and its cmdline names DIR/
  local pid=$1 state cmdline
  [[ "$pid" =~ ^[0-9]+$ ]] || return 1
  state=$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null) || return 1
  [[ "$state" != Z ]] || return 1
  cmdline=$(tr '\0' ' ' 2>/dev/null <"/proc/$pid/cmdline") || return 1
  [[ "$cmdline" == *"$dir/"* ]]
}

recorded_pid() { cat "$dir/run/tbv-$1.pid" 2>/dev/null || true; }

cluster_healthy() {
  local daemon state
  for daemon in munged slurmctld slurmd; do
    pid_alive_in_dir "$(recorded_pid "$daemon")" || return 1
  done
  state=$(SLURM_CONF=$conf timeout 10 sinfo -h -N -n "$node" -o %T 2>/dev/null) || return 1
  [[ "$state" =~ ^(idle|mixed|allocated|completing)$ ]]  # a trailing '*' means not responding
}

print_env() {
  echo "export SLURM_CONF=$conf; export SLURM_LOCAL_DIR=$dir; export SLURM_LOCAL_NODE=$node; export SLURM_LOCAL_PARTITION=local"
}

# --- settings that decide whether a running cluster can be reused

hardware=$(slurmd -C 2>/dev/null | grep '^NodeName=' | head -n1) || true
[[ -n "$hardware" ]] || die "'slurmd -C' printed no NodeName line"
memory_mb=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$hardware")
[[ -n "$memory_mb" ]] || die "no RealMemory in 'slurmd -C' output: $hardware"
# Slurm drains a node configured with more memory than slurmd finds; leave 10 % headroom.
real_memory=$(( memory_mb * 9 / 10 ))
# Keep the topology fields of `slurmd -C`, replace its name and memory.
topology=$(sed -e 's/^NodeName=[^ ]* *//' -e 's/ *RealMemory=[0-9]*//' <<<"$hardware")
extra_conf=${SLURM_LOCAL_EXTRA_CONF:-}
fingerprint=$(printf '%s\n' "$node" "$topology" "$real_memory" "$extra_conf" "$(sha256sum <"$0")" | sha256sum | cut -d' ' -f1)

# --- ports: first free pair, read from /proc/net/tcp{,6} (a probe connection would upset slurmd)

ports_in_use() {
  local file
  for file in /proc/net/tcp /proc/net/tcp6; do
    [[ -r "$file" ]] || continue
    # Column 2 is ADDRESS:PORT in hex; any state (listening, connected, TIME_WAIT) counts as busy.
    awk 'NR > 1 { split($2, a, ":"); print a[2] }' "$file"
  done | sort -u | while read -r hex; do echo $(( 16#$hex )); done
}

ports_claimed_by_other_clusters() {  # ports written in other local clusters' confs (maybe not bound yet)
  local other
  for other in /tmp/*/etc/slurm.conf; do
    [[ -r "$other" && "$other" != "$conf" && -e "${other%/etc/slurm.conf}/$marker_name" ]] || continue
    sed -n 's/^Slurm\(ctld\|d\)Port=\([0-9]*\)$/\2/p' "$other"
  done
}

pick_port_pair() {
  local busy port
  busy=" $( { ports_in_use; ports_claimed_by_other_clusters; } | tr '\n' ' ') "
  for (( port = first_port; port < first_port + 200; port += 2 )); do
    if [[ "$busy" != *" $port "* && "$busy" != *" $((port + 1)) "* ]]; then
      echo "$port"
      return 0
    fi
  done
  return 1
}

# --- building the cluster directory

write_slurm_conf() {  # CTLD_PORT SLURMD_PORT
  local word
  {
    cat <<EOF
# Generated by tests/slurm/start-local-slurm.sh for a private test cluster. Do not edit.
ClusterName=tbvlocal
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$1
SlurmdPort=$2
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket.2,cred_expire=5
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_interval=1,bf_interval=1
ReturnToService=2
KillWait=5
MinJobAge=600
MaxArraySize=1001
NodeName=$node NodeAddr=127.0.0.1 $topology RealMemory=$real_memory State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
    if [[ -n "$extra_conf" ]]; then
      echo "# From SLURM_LOCAL_EXTRA_CONF (a repeated key overrides the value above)"
      for word in $extra_conf; do echo "$word"; done
    fi
  } >"$conf"
}

make_directory_tree() {
  mkdir -p "$dir"
  touch "$dir/$marker_name"
  mkdir -p "$dir"/{etc,state,spool,log,run,munge,munge-key}
  # munged refuses a socket dir without o+x on it and on every parent; the key dir stays private.
  chmod 0755 "$dir" "$dir"/{etc,state,spool,log,run,munge}
  chmod 0700 "$dir/munge-key"
  local parent=$dir
  while [[ "$parent" != / ]]; do
    parent=$(dirname "$parent")
    [[ $(( 0$(stat -c %a "$parent") & 01 )) -ne 0 ]] || die "'$parent' lacks o+x; munged cannot use a socket below it"
  done
}

start_munged() {
  local key=$dir/munge-key/munge.key socket=$dir/munge/munge.socket.2
  if ! mungekey -c -f -k "$key" 2>/dev/null; then
    dd if=/dev/urandom of="$key" bs=1 count=1024 status=none
  fi
  chmod 0600 "$key"
  munged -F --force --key-file="$key" --socket="$socket" --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/log/munged.log" --seed-file="$dir/munge-key/munged.seed" \
    </dev/null >>"$dir/log/munged.out" 2>&1 9>&- &
  echo $! >"$dir/run/tbv-munged.pid"
  local attempt
  for (( attempt = 0; attempt < 100; attempt++ )); do
    if munge -S "$socket" -n 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1; then
      return 0
    fi
    pid_alive_in_dir "$(recorded_pid munged)" || break
    sleep 0.1
  done
  fail_with_logs "munged did not answer on $socket"
}

start_slurm_daemons() {
  # SLURM_CONF in their environment lets stop-local-slurm.sh find slurmstepd processes that
  # double-forked away from slurmd.
  SLURM_CONF=$conf slurmctld -D -i -f "$conf" </dev/null >>"$dir/log/slurmctld.out" 2>&1 9>&- &
  echo $! >"$dir/run/tbv-slurmctld.pid"
  SLURM_CONF=$conf slurmd -D -f "$conf" -N "$node" </dev/null >>"$dir/log/slurmd.out" 2>&1 9>&- &
  echo $! >"$dir/run/tbv-slurmd.pid"
}

fail_with_logs() {
  say "error: $1"
  local file
  for file in "$dir"/log/*; do
    [[ -s "$file" ]] || continue
    echo "----- last lines of $file" >&2
    tail -n 15 "$file" >&2
  done
  bash "$script_dir/stop-local-slurm.sh" "$dir" >&2 || true
  exit 1
}

wait_until_idle() {
  local timeout=${SLURM_LOCAL_START_TIMEOUT:-30} start=$SECONDS state="" daemon
  while (( SECONDS - start < timeout )); do
    state=$(SLURM_CONF=$conf timeout 5 sinfo -h -N -n "$node" -o %T 2>/dev/null || true)
    [[ "$state" != idle ]] || return 0
    for daemon in munged slurmctld slurmd; do
      pid_alive_in_dir "$(recorded_pid "$daemon")" || fail_with_logs "$daemon exited during start-up"
    done
    sleep 0.1
  done
  fail_with_logs "node '$node' not idle after ${timeout}s (last state: '${state:-none}')"
}

warn_if_hostname_not_loopback() {
  local address
  address=$(getent hosts "$(hostname)" | awk '{print $1; exit}')
  if [[ "$address" != 127.* ]]; then
    say "warning: hostname '$(hostname)' resolves to '${address:-nothing}', not 127.x; srun I/O may bind to a non-loopback address"
  fi
}

# --- main

# The lock fd is closed for the daemons (9>&-), or they would hold it for ever.
exec 9>"$dir.lock"
flock -w 60 9 || die "another start/stop holds $dir.lock"

if [[ -e "$dir/$marker_name" ]]; then
  if cluster_healthy && [[ "$(cat "$dir/etc/fingerprint" 2>/dev/null)" == "$fingerprint" ]]; then
    say "cluster in $dir already running"
    print_env
    exit 0
  fi
  say "cluster in $dir is stopped, partial or configured differently; restarting it"
  bash "$script_dir/stop-local-slurm.sh" "$dir" >&2
  rm -rf -- "$dir"
elif [[ -e "$dir" ]] && [[ -n "$(ls -A -- "$dir" 2>/dev/null)" || ! -d "$dir" ]]; then
  rm -f -- "$dir.lock"
  die "'$dir' exists, is not empty and was not created by this script; refusing to use it"
fi

warn_if_hostname_not_loopback
started=$SECONDS
make_directory_tree
# Clusters starting side by side must not pick the same pair before either has bound it: the
# choice and the conf that claims it are made under a lock on /tmp (a directory fd can be flocked).
exec 8</tmp
flock -w 30 8 || die "could not lock /tmp to pick ports"
ctld_port=$(pick_port_pair) || die "no free port pair in $first_port..$((first_port + 199))"
write_slurm_conf "$ctld_port" "$((ctld_port + 1))"
exec 8<&-
echo "$fingerprint" >"$dir/etc/fingerprint"
start_munged
start_slurm_daemons
wait_until_idle
say "cluster up in $dir (node $node, ports $ctld_port/$((ctld_port + 1)), $((SECONDS - started))s)"
print_env
