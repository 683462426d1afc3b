#!/usr/bin/env bash
# configs/reference.yaml end to end: a short procedural log with a deleted crosswalk goes through
# ingest -> groundmesh -> ortho -> rasterize -> perturb -> egoview twice, with configs/test.yaml
# (tbvgen's defaults) and with configs/reference.yaml, and every switch of docs/parity.md is
# checked to have taken effect in what the stages wrote:
#   groundmesh mesh.json edge drop (no extended cells) vs extend (cells past the raster edge kept)
#   ortho      frames.json max_range_m null (no cut) and fill linear_triangulation; more filled
#              pixels than the default; JPEG quantisation tables of quality 95 (default 90)
#   rasterize  record summary window reference_truncated and entity_order file; map pixels differ
#   perturb    bike-lane sidecars reference_overlay (when the town has no bike lane already: then
#              the style is left to the unit tests); colour and dash/solid sidecars carry the
#              painted-only rule, and no dash/solid edit starts from an implicit boundary
#   labels     rasterize/labels.json rule reference (egoview/labels.json visibility reference)
#   egoview    the change gate ran without the depth test (unoccluded == in_image)
#   reference_config_test.sh BUILD_DIR
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: reference_config_test.sh BUILD_DIR}" && pwd)
bin=$build/bin
work=$build/test-scratch/reference_config_test
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
trap 'echo "FAIL: reference_config_test.sh stopped at line $LINENO (exit $?): $BASH_COMMAND"' ERR

id=$("$bin/tbv-simulate" --out "$work/logs" --seed 31 --duration "${SIM_SECONDS:-3}" --changes delete_crosswalk:1 | tail -n1)
annotations=$work/logs/$id.truth/annotations.json
for variant in default reference; do
  base=$([[ $variant == default ]] && echo configs/test.yaml || echo configs/reference.yaml)
  printf 'base: %s\nlabels:\n  annotations: %s\n' "$repo/$base" "$annotations" > "$work/$variant.yaml"
  for stage in ingest groundmesh ortho rasterize perturb egoview; do
    "$bin/tbv-$stage" --config "$work/$variant.yaml" --out "$work/$variant" -q "$work/logs/$id"
  done
done
python3 - "$work" "$id" <<'PY'
import glob, json, os, sys
work, log_id = sys.argv[1:3]
failures = []
def check(what, ok):
    print(f"{'PASS' if ok else 'FAIL'}: {what}")
    if not ok: failures.append(what)
def out(variant, *parts): return os.path.join(work, variant, log_id, *parts)
def load(path): return json.load(open(path))

def jpeg_luma_q0(path):
    """First coefficient of the first quantisation table (libjpeg: 3 at quality 90, 2 at 95)."""
    data = open(path, "rb").read()
    i = 2
    while i < len(data):
        marker, length = data[i + 1], int.from_bytes(data[i + 2:i + 4], "big")
        if marker == 0xDB: return data[i + 5]
        i += 2 + length
    raise ValueError(f"{path}: no DQT")

md, mr = load(out("default", "groundmesh", "mesh.json")), load(out("reference", "groundmesh", "mesh.json"))
check(f"groundmesh: default extends the mesh to the raster's edge ({md['cells']['extended']} cells extended)",
      md["edge"] == "extend" and md["cells"]["extended"] > 0
      and md["cells"]["kept"] == mr["cells"]["kept"] + md["cells"]["extended"])
check("groundmesh: reference drops cells with an unknown corner",
      mr["edge"] == "drop" and mr["cells"]["extended"] == 0)

fd, fr = load(out("default", "ortho", "frames.json")), load(out("reference", "ortho", "frames.json"))
check("ortho: default range rule crop (33.3 m), closing fill",
      abs(fd["max_range_m"] - 33.284271247461902) < 1e-9 and fd["fill"] == "closing")
check("ortho: reference has no range cut and fills by linear triangulation",
      fr["max_range_m"] is None and fr["fill"] == "linear_triangulation")
filled_d = sum(f["filled_fraction"] for f in fd["frames"])
filled_r = sum(f["filled_fraction"] for f in fr["frames"])
check(f"ortho: the triangulation fills more ({filled_r:.3f} vs {filled_d:.3f} summed over frames)", filled_r > filled_d)
qd = {jpeg_luma_q0(p) for p in glob.glob(out("default", "ortho", "*.sensor.jpg"))}
qr = {jpeg_luma_q0(p) for p in glob.glob(out("reference", "ortho", "*.sensor.jpg"))}
check(f"ortho: JPEG quality 90 by default, 95 for the reference (tables {qd} / {qr})", qd == {3} and qr == {2})

rd, rr = load(out("default", "rasterize", "record.json")), load(out("reference", "rasterize", "record.json"))
check("rasterize: snapped window and id order by default",
      rd["summary"]["window"] == "snapped" and rd["summary"]["entity_order"] == "id")
check("rasterize: reference window offset and file order",
      rr["summary"]["window"] == "reference_truncated" and rr["summary"]["entity_order"] == "file")
maps = sorted(os.path.basename(p) for p in glob.glob(out("default", "rasterize", "*.map.png")))
differ = sum(open(out("default", "rasterize", m), "rb").read() != open(out("reference", "rasterize", m), "rb").read() for m in maps)
check(f"rasterize: the offset window changes the map pixels ({differ} of {len(maps)} frames)", maps and differ == len(maps))

def sidecars(variant, change):
    return [load(p) for p in glob.glob(out(variant, "perturb", f"*.{change}.json"))]
bike = [s for s in sidecars("reference", "add_bike_lane") if s["status"] == "ok"]
bike_d = [s for s in sidecars("default", "add_bike_lane") if s["status"] == "ok"]
if bike or bike_d:
    check(f"perturb: bike lanes split_lane by default, reference_overlay for the reference ({len(bike_d)} / {len(bike)})",
          all(s["parameters"]["style"] == "reference_overlay" for s in bike)
          and all(s["parameters"]["style"] == "split_lane" for s in bike_d))
else:
    # The procedural town paints bike lanes, so the change is impossible on every frame here; the
    # style itself is covered by Road.ReferenceOverlayBikeLaneKeepsTheLane and PerturbOptions.*.
    reasons = {s["reason"] for v in ("default", "reference") for s in sidecars(v, "add_bike_lane")}
    check(f"perturb: add_bike_lane impossible on every frame of this town ({reasons}); style checked by unit tests",
          reasons == {"a BIKE lane already exists"})
retyped = [s for c in ("change_lane_marking_color", "change_lane_boundary_dash_solid")
           for s in sidecars("reference", c) if s["status"] == "ok"]
check(f"perturb: {len(retyped)} colour / dash-solid edits under the painted-only rule",
      retyped and all(s["parameters"]["structure_change_allows_implicit"] is False for s in retyped))
dash = [s for s in sidecars("reference", "change_lane_boundary_dash_solid") if s["status"] == "ok"]
check("perturb: no dash/solid edit of an implicit boundary", all(s["parameters"]["seed_mark_type"] != "NONE" for s in dash))

ld, lr = load(out("default", "rasterize", "labels.json")), load(out("reference", "rasterize", "labels.json"))
check("labels: paper rule by default, reference rule for the reference", ld["rule"] == "paper" and lr["rule"] == "reference")
el = load(out("reference", "egoview", "labels.json"))
check("egoview labels: projection-only visibility",
      el["frames"] and all(f["visibility"] == "reference" for f in el["frames"]))
gates = [s["egoview"]["gate"] for s in (load(p) for p in glob.glob(out("reference", "egoview", "*.*.json")))
         if isinstance(s, dict) and "egoview" in s and "gate" in s["egoview"]]
check(f"egoview: {len(gates)} change gates without the depth test",
      gates and all(g["unoccluded"] == g["in_image"] for g in gates))
sys.exit(1 if failures else 0)
PY
