# Shared by submit.sh and resubmit-failed.sh (sourced, not run): how a command is shown in a
# dry run, how a job is submitted, and the sbatch arguments of one array of per-log tasks.

print_command() { printf '%q ' "$@"; echo; }

submit() {  # sbatch ARGS... -> prints the job id
  local reply
  reply=$(sbatch --parsable "$@") || return 1
  echo "${reply%%;*}"
}

# log_array_args OFFSET ARRAY_SPEC LIST_FILE -> sets `args`: the sbatch arguments of an array
# whose task i runs line OFFSET+i+1 of LIST_FILE through task.sh. Uses the caller's `common`,
# `max_parallel`, `out`, `config`, `script_dir` and `log_cmd`.
log_array_args() {
  args=("${common[@]}" --job-name=tbv-log --array="$2%$max_parallel"
        --output="$out/slurm/log_%A_%a.out"
        "$script_dir/task.sh" --list "$3" --offset "$1" --out "$out" --config "$config"
        -- "${log_cmd[@]}")
}
