#!/usr/bin/env bash
# ortho.output_format: png end to end: a short procedural log goes through `make corpus` with PNG
# orthoimages, then tbv-report and tbv-accuracy read them. Every reader finds the orthoimage
# through the stage's record (core/stage_outputs.h), so nothing may open a <ts>.sensor.jpg.
# Checks: ortho wrote <ts>.sensor.png only; the BEV samples carry <key>.sensor.png members whose bytes
# are the stage's files; verify_corpus.py passes; the report draws the BEV rows; tbv-accuracy
# measures the PNG frames (offset < 1 px and PSNR above the floor, as accuracy_test.sh).
#   png_output_test.sh BUILD_DIR
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: png_output_test.sh BUILD_DIR}" && pwd)
bin=$build/bin
work=$build/test-scratch/png_output_test
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
trap 'echo "FAIL: png_output_test.sh stopped at line $LINENO (exit $?): $BASH_COMMAND"' ERR

id=$("$bin/tbv-simulate" --out "$work/logs" --seed 21 --duration "${SIM_SECONDS:-3}" | tail -n1)
printf 'base: %s\ningest:\n  require_camera_images: true\northo:\n  output_format: png\n' \
  "$repo/configs/test.yaml" > "$work/config.yaml"
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/logs" OUT="$work/out" \
  CONFIG="$work/config.yaml" -j2 > "$work/corpus.txt" 2>&1 || { cat "$work/corpus.txt"; exit 1; }
"$bin/tbv-report" --out "$work/out" > "$work/report.txt"
"$bin/tbv-accuracy" --config "$work/config.yaml" --out "$work/out" --truth "$work/logs/$id.truth" \
  --write "$work/accuracy.json" "$work/logs/$id" > /dev/null
python3 scripts/verify_corpus.py "$work/out" --quiet
python3 - "$work/out" "$id" "$work/accuracy.json" <<'PY'
import glob, json, os, sys, tarfile
out, log_id, accuracy = sys.argv[1:4]
ortho = os.path.join(out, log_id, "ortho")
pngs = sorted(glob.glob(os.path.join(ortho, "*.sensor.png")))
jpgs = glob.glob(os.path.join(ortho, "*.sensor.jpg"))
assert pngs and not jpgs, f"ortho wrote {len(pngs)} png and {len(jpgs)} jpg orthoimages"
members = {}
for shard in glob.glob(os.path.join(out, "shards", "*.tar")):
    with tarfile.open(shard) as tar:
        for m in tar.getmembers():
            if "__bev.sensor." in m.name:  # the ego-view sample's .sensor.jpg is the camera JPEG
                members[m.name] = tar.extractfile(m).read()
assert members and all(n.endswith(".sensor.png") for n in members), sorted(members)[:3]
for name, data in members.items():
    ts = os.path.basename(name).split("__")[0]
    with open(os.path.join(ortho, ts + ".sensor.png"), "rb") as f:
        assert f.read() == data, f"{name}: not the stage's PNG"
report = os.path.join(out, "report")
assert os.path.getsize(os.path.join(report, "contact_sheet.png")) > 0
thumbs = glob.glob(os.path.join(report, "thumbs", "*.jpg"))
assert thumbs, "the report drew no frame"
r = json.load(open(accuracy))
m = r["mean_after_warmup"] or r["mean"]
assert "bev" in r["views"], r["views"]
assert r["mean"]["frames"] == len(pngs), (r["mean"]["frames"], len(pngs))  # every PNG frame measured
assert m["offset_px"] < 1.0 and m["psnr_db"] > 20.0, m
print(f"PASS: png orthoimages: {len(pngs)} frames, {len(members)} shard members .sensor.png, "
      f"{len(thumbs)} report rows, accuracy offset {m['offset_px']:.3f} px, PSNR {m['psnr_db']:.2f} dB")
PY
