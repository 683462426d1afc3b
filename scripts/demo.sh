#!/usr/bin/env bash
# The demo behind `make demo`: simulate a procedural-town log (and, when the shared Argoverse
# sample data is present, a real-log-mode log driven by its map, poses and calibration),
# regenerate their corpus end to end, and write a report with pictures.
#   scripts/demo.sh [OUT_DIR]        (default demo-out; BUILD=<build dir>, default build)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
out=${1:-demo-out}
build=${BUILD:-build}
bin="$build/bin"
config=configs/demo.yaml
sample_log=${TBV_SAMPLE_DATA:-../shared/data}/av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede

mkdir -p "$out/logs"
echo "== simulating a procedural town (${DEMO_SECONDS:-8} s of driving)"
"$bin/tbv-simulate" --out "$out/logs" --seed 1 --duration "${DEMO_SECONDS:-8}" --changes "delete_crosswalk:1" \
  | tail -n1 > "$out/procedural_log_id.txt"
if [[ -d "$sample_log" ]]; then
  echo "== simulating cameras and LiDAR on the real Argoverse log $(basename "$sample_log")"
  "$bin/tbv-simulate" --out "$out/logs" --from-log "$sample_log" --duration "${DEMO_REAL_SECONDS:-4}" \
    | tail -n1 > "$out/real_log_id.txt"
fi

echo "== regenerating the corpus"
set +e
make --no-print-directory corpus BUILD="$build" SKIP_BUILD=1 LOGS="$out/logs" OUT="$out/corpus" CONFIG="$config" -j"$(nproc)"
status=$?
set -e

echo "== accuracy of the orthoimages against the simulator's ground truth"
proc_id=$(cat "$out/procedural_log_id.txt")
"$bin/tbv-accuracy" --config "$config" --out "$out/corpus" --truth "$out/logs/$proc_id.truth" \
  --write "$out/corpus/accuracy.json" "$out/logs/$proc_id" > /dev/null || true

echo "== report"
"$bin/tbv-report" --out "$out/corpus"
echo
echo "Corpus:   $out/corpus/manifest.json ($(ls "$out/corpus/shards" | wc -l) shard(s))"
echo "Picture:  $out/corpus/report/contact_sheet.png"
echo "Report:   $out/corpus/report/index.html"
exit $status
