#!/usr/bin/env bash
# The pictures of the documentation that show the real sample log and a simulated log, made by
# the executables themselves (behind `make doc-images`):
#   docs/images/map_raster_7fab2350.png            the map raster of log 7fab2350 around its first
#                                                  pose (tbv_doc_picture map-raster), docs/stages/rasterize.md
#   docs/images/perturb_contact_sheet_7fab2350.png tbv-perturb's --preview contact sheet of the
#                                                  log's frame, docs/stages/perturb.md
#   docs/images/sim_ring_cameras.png               the 7 ring cameras of a short tbv-simulate log
#                                                  (tbv_doc_picture ring-cameras), docs/stages/simulate.md
# The sample data is read where it is ($TBV_SAMPLE_DATA, default ../shared/data beside the
# project); the intermediate outputs go to a temporary folder, removed at the end.
#   scripts/make-doc-images.sh        (BUILD=<build dir>, default build)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
bin=${BUILD:-build}/bin
images=docs/images
sample_log=${TBV_SAMPLE_DATA:-../shared/data}/av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede
for exe in tbv_doc_picture tbv-simulate tbv-ingest tbv-perturb; do
  [[ -x "$bin/$exe" ]] || { echo "make-doc-images: $bin/$exe is missing (make build first)" >&2; exit 2; }
done
[[ -d "$sample_log" ]] || { echo "make-doc-images: no sample log at $sample_log (set TBV_SAMPLE_DATA)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== $images/map_raster_7fab2350.png"
"$bin/tbv_doc_picture" map-raster "$sample_log" "$images/map_raster_7fab2350.png"

echo "== $images/perturb_contact_sheet_7fab2350.png"
# The default configuration, but the sample log has no camera images.
printf 'base: %s\ningest:\n  require_camera_images: false\n' "$repo/configs/default.yaml" > "$work/config.yaml"
"$bin/tbv-ingest" --config "$work/config.yaml" --out "$work/out" -q "$sample_log"
"$bin/tbv-perturb" --config "$work/config.yaml" --out "$work/out" -q --preview "$sample_log"
perturb_dir="$work/out/$(basename "$sample_log")/perturb"
# The first frame where all six changes are possible (six negatives), else the first frame.
shopt -s nullglob
sheets=("$perturb_dir"/preview/*.contact.png)
((${#sheets[@]} > 0)) || { echo "make-doc-images: tbv-perturb wrote no contact sheet" >&2; exit 1; }
sheet=${sheets[0]}
for candidate in "${sheets[@]}"; do
  negatives=("$perturb_dir/$(basename "$candidate" .contact.png)".*.map.png)
  if ((${#negatives[@]} == 6)); then sheet=$candidate; break; fi
done
cp "$sheet" "$images/perturb_contact_sheet_7fab2350.png"

echo "== $images/sim_ring_cameras.png"
# A small, quick procedural log (seed 42, a quarter second, coarse LiDAR, a 90 m scene): the
# picture needs one image per camera.
printf 'sim:\n  scene:\n    radius_m: 90.0\n  truth:\n    orthophoto_m_per_px: 0.1\n' > "$work/sim.yaml"
log_id=$("$bin/tbv-simulate" --out "$work/sim" --seed 42 --duration 0.25 --lidar-azimuth-step-deg 4 \
  --config "$work/sim.yaml" | tail -n1)
"$bin/tbv_doc_picture" ring-cameras "$work/sim/$log_id" "$images/sim_ring_cameras.png"

echo "== written: $images/map_raster_7fab2350.png $images/perturb_contact_sheet_7fab2350.png $images/sim_ring_cameras.png"
