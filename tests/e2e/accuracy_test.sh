#!/usr/bin/env bash
# Geometric accuracy of the BEV chain against simulated ground truth: a procedural-town log and
# (when the shared sample data is present) a real-log-mode log go through ingest -> groundmesh ->
# ortho, and tbv-accuracy compares every orthoimage with the simulator's world texture.
# Floors: tight, so that a regression fails: each is the figure measured on these logs (listed
# beside it; docs/stages/accuracy.md) less a small margin — registration offset +0.2 px, PSNR
# -1.5 dB, coverage -2 points, ego on-paint -1.5 points, ego corner offset +0.5 px — and corner
# coverage (the valid share of the crop's ground beyond 25 m from the ego, where the old 25 m
# casting range and the dropped mesh edge left the corners unobserved) >= 0.9. A change that
# moves a figure on purpose re-measures it and moves its floor in the FLOORS table below.
# The ego-view map (tbv-egoview on the same logs, measured by accuracy/ego_accuracy.h from the truth):
# rendered marking pixels within 30 m on same-kind paint, median crosswalk-corner offset,
# markings drawn over parked cars < 2 % of the occluded marking pixels, with at least
# EGO_MIN_HIDDEN_PX correctly hidden ones on the procedural log.
# Then an ego-view-only run (ingest + egoview, no ortho stages) of a procedural log whose world
# lost a crosswalk (the demo's --changes delete_crosswalk:1) must be measurable, with the stale
# crosswalk's pixels left out of the on-paint figure.
#   accuracy_test.sh BUILD_DIR          writes BUILD_DIR/test-scratch/accuracy_test/*.json
#   ORTHO_SET=key=value (e.g. ortho.max_range_m=25, the old casting range) overrides one ortho key
#   for a comparison run (docs/parity.md); the floors stay the same, so such a run may FAIL while
#   printing its figures.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: accuracy_test.sh BUILD_DIR}" && pwd)
bin=$build/bin
work=$build/test-scratch/accuracy_test
# kind: offset_px < , psnr_db > , coverage > , corner_coverage >= , ego_on_paint > , ego_corner_px <
# measured (tbv-accuracy, means after warm-up):
#   procedural seed 5, 4 s:     0.056 px, 25.77 dB, 99.97 %, 98.8 %, 99.33 %, 0.96 px
#   real-log mode 7fab2350, 3 s: 0.018 px, 29.05 dB, 86.4 %,  99.5 %, 99.99 %, (no corner in view)
#   ego-only seed 1, 4 s:        on paint 98.35 %, corner 0.49 px
FLOORS='{"procedural": [0.26, 24.25, 0.98, 0.9, 0.978, 1.5],
         "real": [0.22, 27.5, 0.84, 0.9, 0.985, 1.5],
         "ego_only": [null, null, null, null, 0.968, 1.0]}'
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
  python3 - "$work/$id.json" "$FLOORS" "$([[ $id == "${logs[0]}" ]] && echo procedural || echo real)" \
    "$([[ $id == "${logs[0]}" ]] && echo "$min_hidden" || echo 0)" <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1])); kind = sys.argv[3]; min_hidden = int(sys.argv[4])
offset_max, psnr_min, coverage_min, corner_coverage_min, on_paint_min, corner_max = json.loads(sys.argv[2])[kind]
m = r["mean_after_warmup"] or r["mean"]
ok = (m["offset_px"] < offset_max and m["coverage"] > coverage_min and m["psnr_db"] > psnr_min
      and m["corner_coverage"] >= corner_coverage_min)
print(f"{'PASS' if ok else 'FAIL'}: {r['log_id']} ({kind}): {m['frames']} frames after warm-up: offset {m['offset_px']:.3f} px "
      f"(floor {offset_max}), coverage {100 * m['coverage']:.2f} % (floor {100 * coverage_min:.0f}; observed "
      f"{100 * m['coverage_observed']:.1f} %), corner coverage {100 * m['corner_coverage']:.1f} % of {m['corner_ground_px']} px "
      f"(floor {100 * corner_coverage_min:.0f}), PSNR {m['psnr_db']:.2f} dB (floor {psnr_min}; within 25 m {m['psnr_within_25m_db']:.2f} dB)")
e = r["egoview"]["mean"]
corner = r["ego_corner_offset_px"]
# The real log's first 3 s see no crosswalk corner within 30 m: corners are required on the
# procedural log only.
corner_ok = corner < corner_max if corner is not None else kind != "procedural"
ego_ok = (r["ego_marking_on_paint"] > on_paint_min and corner_ok
          and e["occluded_marking_drawn"] < 0.02 and e["occluded_hidden_px"] >= min_hidden)
print(f"{'PASS' if ego_ok else 'FAIL'}: {r['log_id']}: ego view, {e['frames']} frames: markings on paint "
      f"{100 * r['ego_marking_on_paint']:.2f} % of {e['marking_px']} px (floor {100 * on_paint_min:.1f}; as painted "
      f"{100 * e['marking_on_paint_as_painted']:.1f} %, footprint {100 * e['marking_on_paint_footprint']:.1f} %), crosswalk "
      f"corners {e['corners_measured']}: median offset {corner if corner is None else f'{corner:.2f}'} px (floor {corner_max}), "
      f"occluded markings drawn {100 * e['occluded_marking_drawn']:.2f} % ({e['occluded_hidden_px']} px hidden, "
      f"{e['occluded_marking_drawn_px']} drawn)")
sys.exit(0 if ok and ego_ok else 1)
PY
done

# The ego view alone, on a log whose world lost the crosswalk nearest the drive.
ego_id=$("$bin/tbv-simulate" --out "$work/logs-ego" --seed 1 --duration "${EGO_SECONDS:-4}" --changes delete_crosswalk:1 | tail -n1)
"$bin/tbv-ingest" --config configs/test.yaml --out "$work/out-ego" -q "$work/logs-ego/$ego_id"
"$bin/tbv-egoview" --config configs/test.yaml "${ego_world[@]}" --out "$work/out-ego" -q "$work/logs-ego/$ego_id"
"$bin/tbv-accuracy" --config configs/test.yaml --out "$work/out-ego" --truth "$work/logs-ego/$ego_id.truth" \
  --write "$work/$ego_id.ego.json" "$work/logs-ego/$ego_id" > /dev/null
python3 - "$work/$ego_id.ego.json" "$FLOORS" <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1]))
on_paint_min, corner_max = json.loads(sys.argv[2])["ego_only"][4:]
e = r["egoview"]["mean"]
corner = r["ego_corner_offset_px"]
ok = (r["views"] == ["egoview"] and "mean" not in r and r["ego_marking_on_paint"] > on_paint_min
      and corner is not None and corner < corner_max
      and e["marking_in_real_change_px"] > 0 and r["egoview"]["real_changes_left_out"] == 1)
print(f"{'PASS' if ok else 'FAIL'}: {r['log_id']}: ego view only (views {r['views']}), {e['frames']} frames: markings on "
      f"paint {100 * r['ego_marking_on_paint']:.1f} % of {e['marking_px']} px, {e['marking_in_real_change_px']} px on "
      f"the deleted crosswalk left out")
sys.exit(0 if ok else 1)
PY
exit $status
