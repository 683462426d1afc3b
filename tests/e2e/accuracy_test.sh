#!/usr/bin/env bash
# Geometric accuracy of the BEV chain against simulated ground truth: a procedural-town log and
# (when the shared sample data is present) a real-log-mode log go through ingest -> groundmesh ->
# ortho, and tbv-accuracy compares every orthoimage with the simulator's world texture.
# Floors (after warm-up): registration offset < 1 px (2 cm); coverage > 80 % (valid share of the
# window's ground); corner coverage >= CORNER_FLOOR (default 0.8; the valid share of the ground
# beyond 25 m from the ego: the crop's corners, which the old 25 m casting range never observed,
# 47 % on the procedural log; docs/parity.md);
# PSNR above PSNR_FLOOR_DB (default 20 dB, see docs/stages/ortho.md for why).
# The ego-view map (tbv-egoview on the same logs, measured by sim/ego_accuracy.h from the truth):
# rendered marking pixels within 30 m on same-kind paint > 90 %, median crosswalk-corner offset
# < EGO_CORNER_FLOOR_PX (default 3 px), markings drawn over parked cars < 2 % of the occluded
# marking pixels, with at least EGO_MIN_HIDDEN_PX correctly hidden ones on the procedural log.
# Then an ego-view-only run (ingest + egoview, no ortho stages) of a procedural log whose world
# lost a crosswalk (the demo's --changes delete_crosswalk:1) must be measurable, with the stale
# crosswalk's pixels left out of the on-paint figure (> 90 % again).
#   accuracy_test.sh BUILD_DIR          writes BUILD_DIR/test-scratch/accuracy_test/*.json
#   ORTHO_SET=key=value (e.g. ortho.max_range_m=25, the old casting range) overrides one ortho key
#   for a comparison run (docs/parity.md); the floors stay the same.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: accuracy_test.sh BUILD_DIR}" && pwd)
bin=$build/bin
work=$build/test-scratch/accuracy_test
floor=${PSNR_FLOOR_DB:-20}
corner_floor=${EGO_CORNER_FLOOR_PX:-3}
corner_coverage_floor=${CORNER_FLOOR:-0.8}
# Correctly hidden marking pixels required on the procedural log, so the occlusion figure is
# not vacuous: the town parks two cars over the bike-lane lines (sim.town.kerb_cars) and seed 5
# drives past one of them (765 pixels hidden when measured).
min_hidden=${EGO_MIN_HIDDEN_PX:-100}
# The simulator paints (configs/sim.yaml texture:) single lines 0.15 m and the lines of a double
# mark 0.12 m wide at +-0.15 m; the ego view draws every line egoview.line_width_m wide at
# +-egoview.double_line_offset_m (defaults 0.15 m / 0.19 m, the TbV convention). The world's
# geometry is drawn (0.12 m fits inside both line kinds) so that "on paint" measures the
# registration, not the convention.
ego_world=(--set egoview.line_width_m=0.12 --set egoview.double_line_offset_m=0.15)
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
sample=${TBV_SAMPLE_DATA:-$repo/../shared/data}/av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede

logs=()
logs+=("$("$bin/tbv-simulate" --out "$work/logs" --seed 5 --duration "${SIM_SECONDS:-4}" | tail -n1)")
if [[ -d "$sample" ]]; then
  logs+=("$("$bin/tbv-simulate" --out "$work/logs" --from-log "$sample" --duration "${REAL_SECONDS:-3}" | tail -n1)")
elif [[ -n "${CI:-}" && "${CI}" != 0 && "${CI}" != false ]]; then
  echo "FAIL: CI is set but the shared sample log $sample was not found (set TBV_SAMPLE_DATA)"; exit 1
fi
status=0
for id in "${logs[@]}"; do
  for stage in ingest groundmesh ortho; do
    "$bin/tbv-$stage" --config configs/test.yaml ${ORTHO_SET:+--set "$ORTHO_SET"} --out "$work/out" -q "$work/logs/$id"
  done
  "$bin/tbv-egoview" --config configs/test.yaml "${ego_world[@]}" --out "$work/out" -q "$work/logs/$id"
  # The same frames without the depth test: what "would be drawn" behind a parked car.
  "$bin/tbv-ingest" --config configs/test.yaml --out "$work/out-unoccluded" -q "$work/logs/$id"
  "$bin/tbv-egoview" --config configs/test.yaml "${ego_world[@]}" --set egoview.occlusion=false \
    --out "$work/out-unoccluded" -q "$work/logs/$id"
  "$bin/tbv-accuracy" --config configs/test.yaml --out "$work/out" --truth "$work/logs/$id.truth" \
    --ego-unoccluded-out "$work/out-unoccluded" \
    --write "$work/$id.json" "$work/logs/$id" > /dev/null
  python3 - "$work/$id.json" "$floor" "$corner_floor" "$([[ $id == "${logs[0]}" ]] && echo "$min_hidden" || echo 0)" \
    "$([[ $id == "${logs[0]}" ]] && echo first || echo other)" "$corner_coverage_floor" \
    <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1])); floor = float(sys.argv[2]); corner_floor = float(sys.argv[3])
min_hidden = int(sys.argv[4]); corner_coverage_floor = float(sys.argv[6])
m = r["mean_after_warmup"] or r["mean"]
ok = (m["offset_px"] < 1.0 and m["coverage"] > 0.8 and m["psnr_db"] > floor
      and m["corner_coverage"] >= corner_coverage_floor)
print(f"{'PASS' if ok else 'FAIL'}: {r['log_id']}: {m['frames']} frames after warm-up: offset {m['offset_px']:.3f} px, "
      f"coverage {100 * m['coverage']:.1f} % (observed {100 * m['coverage_observed']:.1f} %), "
      f"corner coverage {100 * m['corner_coverage']:.1f} % of {m['corner_ground_px']} px (floor {corner_coverage_floor}), "
      f"PSNR {m['psnr_db']:.2f} dB (floor {floor} dB; within 25 m {m['psnr_within_25m_db']:.2f} dB)")
e = r["egoview"]["mean"]
corner = r["ego_corner_offset_px"]
# The real log's first 3 s see no crosswalk corner within 30 m: corners are required on the
# procedural log (the first) only.
corner_ok = corner < corner_floor if corner is not None else not sys.argv[5] == "first"
ego_ok = (r["ego_marking_on_paint"] > 0.9 and corner_ok
          and e["occluded_marking_drawn"] < 0.02 and e["occluded_hidden_px"] >= min_hidden)
print(f"{'PASS' if ego_ok else 'FAIL'}: {r['log_id']}: ego view, {e['frames']} frames: markings on paint "
      f"{100 * r['ego_marking_on_paint']:.1f} % of {e['marking_px']} px (as painted {100 * e['marking_on_paint_as_painted']:.1f} %, "
      f"footprint {100 * e['marking_on_paint_footprint']:.1f} %), crosswalk corners {e['corners_measured']}: median offset "
      f"{corner if corner is None else f'{corner:.2f}'} px (floor {corner_floor}), occluded markings drawn "
      f"{100 * e['occluded_marking_drawn']:.2f} % ({e['occluded_hidden_px']} px hidden, {e['occluded_marking_drawn_px']} drawn)")
sys.exit(0 if ok and ego_ok else 1)
PY
done

# The ego view alone, on a log whose world lost the crosswalk nearest the drive.
ego_id=$("$bin/tbv-simulate" --out "$work/logs-ego" --seed 1 --duration "${EGO_SECONDS:-4}" --changes delete_crosswalk:1 | tail -n1)
"$bin/tbv-ingest" --config configs/test.yaml --out "$work/out-ego" -q "$work/logs-ego/$ego_id"
"$bin/tbv-egoview" --config configs/test.yaml "${ego_world[@]}" --out "$work/out-ego" -q "$work/logs-ego/$ego_id"
"$bin/tbv-accuracy" --config configs/test.yaml --out "$work/out-ego" --truth "$work/logs-ego/$ego_id.truth" \
  --write "$work/$ego_id.ego.json" "$work/logs-ego/$ego_id" > /dev/null
python3 - "$work/$ego_id.ego.json" <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1]))
e = r["egoview"]["mean"]
ok = (r["views"] == ["egoview"] and "mean" not in r and r["ego_marking_on_paint"] > 0.9
      and e["marking_in_real_change_px"] > 0 and r["egoview"]["real_changes_left_out"] == 1)
print(f"{'PASS' if ok else 'FAIL'}: {r['log_id']}: ego view only (views {r['views']}), {e['frames']} frames: markings on "
      f"paint {100 * r['ego_marking_on_paint']:.1f} % of {e['marking_px']} px, {e['marking_in_real_change_px']} px on "
      f"the deleted crosswalk left out")
sys.exit(0 if ok else 1)
PY
exit $status
