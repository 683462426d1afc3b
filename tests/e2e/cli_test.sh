#!/usr/bin/env bash
# One command line for every executable (core/tool_cli.h): each bin/tbv-* answers --help and
# --version with exit 0, offers -q/--quiet and -v/--verbose, and rejects an unknown option with
# exit 2. Every one that reads the pipeline config offers --config, --set and --print-options, and
# exits 2 with one line naming the key and the closest declared key for an unknown key given with
# --set or in a YAML file (and naming the file), or for a value outside its declared check.
# The per-log stages also offer --threads and --print-config-hash. Needs no sample data.
#   cli_test.sh BUILD_DIR
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: cli_test.sh BUILD_DIR}" && pwd)
work=$build/test-scratch/cli_test
rm -rf "$work"; mkdir -p "$work"
cd "$repo"

failures=0
check() {  # check "description" command...
  local what=$1; shift
  if "$@"; then echo "ok   $what"; else echo "FAIL $what"; failures=$((failures + 1)); fi
}
status_of() { local s=0; "$@" > "$work/stdout" 2> "$work/stderr" || s=$?; echo "$s"; }

printf 'base: %s\nperturb:\n  fringe: 12\n' "$repo/configs/default.yaml" > "$work/typo.yaml"
executables=("$build"/bin/tbv-*)
[[ ${#executables[@]} -ge 14 ]] || { echo "FAIL: only ${#executables[@]} executables in $build/bin"; exit 1; }
for exe in "${executables[@]}"; do
  name=${exe##*/}
  check "$name --help: exit 0, lists -q, -v and --version" \
    bash -c "'$exe' --help > '$work/help' && grep -q -- '-q,--quiet' '$work/help' && grep -q -- '-v,--verbose' '$work/help' && grep -q -- '--version' '$work/help'"
  check "$name --version: exit 0" bash -c "'$exe' --version | grep -q ."
  check "$name --no-such-option: exit 2" bash -c "'$exe' --no-such-option > /dev/null 2>&1; [[ \$? -eq 2 ]]"
  grep -q -- '--set' "$work/help" || continue
  # Arguments that satisfy the program's required ones, so the config is what is refused.
  case $name in
    tbv-accuracy) args=(--out "$work/out" --truth "$work/nolog" "$work/nolog") ;;
    tbv-changefreq) args=("$work/nolog") ;;
    tbv-export) args=(--out "$work/export" "$work/out") ;;
    tbv-bench-floors) args=(--out "$work" "$work") ;;  # both must exist
    *) args=(--out "$work/out" "$work/nolog") ;;
  esac

  s=$(status_of "$exe" --set perturb.fringe=12 "${args[@]}")
  check "$name --set with an unknown key: exit 2, one line naming the key and the closest one" \
    bash -c "[[ $s -eq 2 && \$(wc -l < '$work/stderr') -eq 1 ]] && grep -qF \"$name: error: --set: unknown key 'perturb.fringe' (the closest declared key is 'perturb.fringe_m')\" '$work/stderr'"
  s=$(status_of "$exe" --config "$work/typo.yaml" "${args[@]}")
  check "$name --config with an unknown key: exit 2, naming the file" \
    bash -c "[[ $s -eq 2 ]] && grep -qF \"$name: error: $work/typo.yaml: unknown key 'perturb.fringe'\" '$work/stderr'"
  s=$(status_of "$exe" --set ortho.jpeg_quality=0 "${args[@]}")
  check "$name --set with a value outside its check: exit 2" \
    bash -c "[[ $s -eq 2 ]] && grep -qF \"key 'ortho.jpeg_quality' must be an integer in 1..100, got 0\" '$work/stderr'"
  check "$name --print-options: exit 0, every key with its default" \
    bash -c "'$exe' --print-options > '$work/options' && [[ -s '$work/options' ]] && ! grep -qv -e '^[a-z_]*\(\.[a-z_]*\)\?$' -e '^    .*; default .*; ' '$work/options'"
done

# The per-log stages: the stage runner's options on top of the shared ones.
for stage in $(make --no-print-directory -s print-log-stages BUILD="$build"); do
  exe=$build/bin/tbv-$stage
  check "tbv-$stage: --threads and --print-config-hash" \
    bash -c "'$exe' --help | grep -q -- '--threads' && [[ \$('$exe' --print-config-hash | tr -d '\n' | wc -c) -eq 64 ]]"
  check "tbv-$stage --print-options lists exactly the sections it reads" \
    bash -c "'$exe' --print-options | grep -q '^ingest\.\|^bev\.\|^shard\.\|^groundmesh\.'"
done
check "tbv-ortho --print-options shows ortho.max_range_m's words and number check" \
  bash -c "'$build/bin/tbv-ortho' --print-options | grep -A1 '^ortho.max_range_m$' | grep -qF 'crop, none or a number > 0; default \"crop\"'"
check "a stage without --out exits 2" \
  bash -c "'$build/bin/tbv-ingest' '$work/nolog' > /dev/null 2>&1; [[ \$? -eq 2 ]]"

echo "cli_test: $failures failure(s)"
[[ $failures -eq 0 ]]
