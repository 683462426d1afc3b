#!/usr/bin/env bash
# Geometric accuracy of the BEV chain against simulated ground truth: a procedural-town log and
# (when the shared sample data is present) a real-log-mode log go through ingest -> groundmesh ->
# ortho, and tbv-accuracy compares every orthoimage with the simulator's world texture.
# Floors (after warm-up): registration offset < 1 px (2 cm); coverage > 80 % (valid share of the
# window's ground);
# PSNR above PSNR_FLOOR_DB (default 20 dB, see docs/stages/ortho.md for why).
#   accuracy_test.sh BUILD_DIR          writes BUILD_DIR/test-scratch/accuracy_test/*.json
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: accuracy_test.sh BUILD_DIR}" && pwd)
bin=$build/bin
work=$build/test-scratch/accuracy_test
floor=${PSNR_FLOOR_DB:-20}
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
sample=${TBV_SAMPLE_DATA:-$repo/../shared/data}/av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede

logs=()
logs+=("$("$bin/tbv-simulate" --out "$work/logs" --seed 5 --duration "${SIM_SECONDS:-4}" | tail -n1)")
if [[ -d "$sample" ]]; then
  logs+=("$("$bin/tbv-simulate" --out "$work/logs" --from-log "$sample" --duration "${REAL_SECONDS:-3}" | tail -n1)")
fi
status=0
for id in "${logs[@]}"; do
  for stage in ingest groundmesh ortho; do
    "$bin/tbv-$stage" --config configs/test.yaml --out "$work/out" -q "$work/logs/$id"
  done
  "$bin/tbv-accuracy" --config configs/test.yaml --out "$work/out" --truth "$work/logs/$id.truth" \
    --write "$work/$id.json" "$work/logs/$id" > /dev/null
  python3 - "$work/$id.json" "$floor" <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1])); floor = float(sys.argv[2])
m = r["mean_after_warmup"] or r["mean"]
ok = m["offset_px"] < 1.0 and m["coverage"] > 0.8 and m["psnr_db"] > floor
print(f"{'PASS' if ok else 'FAIL'}: {r['log_id']}: {m['frames']} frames after warm-up: offset {m['offset_px']:.3f} px, "
      f"coverage {100 * m['coverage']:.1f} % (observed {100 * m['coverage_observed']:.1f} %), PSNR {m['psnr_db']:.2f} dB (floor {floor} dB)")
sys.exit(0 if ok else 1)
PY
done
exit $status
