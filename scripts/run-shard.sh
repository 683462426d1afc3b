#!/usr/bin/env bash
# The shard step of `make corpus`: re-packs the shards only when a log's outputs, the config or
# the tbv-shard binary changed (stamp OUT/.tbv/shard.stamp), then prints the corpus summary.
#   run-shard.sh OUT CONFIG LOG_DIR...
# Exit status: 0 when every log is in the corpus, 1 when some logs failed (they are listed in
# OUT/manifest.json), other values on errors.
set -euo pipefail
[[ $# -ge 3 ]] || { echo "usage: run-shard.sh OUT CONFIG LOG_DIR..." >&2; exit 2; }
out=$1; config=$2; shift 2
exe="${TBV_BIN_DIR:-build/bin}/tbv-shard"
[[ -x "$exe" ]] || { echo "run-shard.sh: $exe not found (run make build)" >&2; exit 2; }
stamp="$out/.tbv/shard.stamp"

key=$({
  echo "binary $(sha256sum "$exe" | cut -d' ' -f1)"
  echo "config $("$exe" --config "$config" --print-config-hash)"
  for d in "$@"; do
    id=$(basename "${d%/}")
    echo "log $id $(dirname "${d%/}")"
    for s in "$out/$id"/.tbv/*.stamp; do
      if [[ -f "$s" ]]; then echo "stamp ${s##*/} $(sha256sum < "$s" | cut -d' ' -f1)"; fi
    done
  done
} | sha256sum | cut -d' ' -f1)

if [[ -f "$stamp" && -f "$out/manifest.json" && "$(cat "$stamp")" == "$key" ]]; then
  echo "[corpus] shards: up to date ($out/manifest.json)"
  failed=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["failed_logs"]))' "$out/manifest.json")
  [[ "$failed" == 0 ]] && exit 0 || { echo "[corpus] $failed log(s) failed: see $out/manifest.json"; exit 1; }
fi

rm -f "$stamp"
set +e
"$exe" --config "$config" --out "$out" -q "$@"
status=$?
set -e
if [[ $status -le 1 ]]; then
  mkdir -p "$out/.tbv"
  printf '%s\n' "$key" > "$stamp.tmp.$$" && mv -f "$stamp.tmp.$$" "$stamp"
fi
exit $status
