#!/usr/bin/env bash
# The bad-input catalogue: damaged copies of one short simulated log, side by side with the
# good log, through the real executables (`make corpus`). For each case: the log is failed with
# one line naming the file and the problem (manifest and the stage's record, exit status 1 of
# that stage seen as FAILED), or the damage is tolerated and counted where documented; the good
# log is complete; no shard holds an image that does not decode in full.
# Bad copies are hard links of the good log with the damaged files replaced (never edited in
# place), so the test stays small.
# Usage: bad_inputs_test.sh BUILD_DIR [WORK_DIR]   (SIM_LOG=DIR: use that simulated log as the good one)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: bad_inputs_test.sh BUILD_DIR [WORK_DIR]}" && pwd)
work=${2:-$build/test-scratch/bad_inputs_test}
bin="$build/bin"
damage="$bin/tbv_damage_log"
rm -rf "$work"; mkdir -p "$work/data"
cd "$repo"
trap 'echo "FAIL: bad_inputs_test.sh stopped at line $LINENO (exit $?): $BASH_COMMAND"' ERR

pass=0; failures=0
check() {  # check "description" command...
  local what=$1; shift
  if "$@"; then echo "PASS: $what"; pass=$((pass + 1)); else echo "FAIL: $what"; failures=$((failures + 1)); fi
}

if [[ -n "${SIM_LOG:-}" ]]; then  # a log simulated before (same seed and duration), to save time
  base=$(cd "$SIM_LOG" && pwd); good=$(basename "$base")
else
  "$bin/tbv-simulate" --out "$work/sim" --seed 41 --duration "${SIM_SECONDS:-2}" > "$work/sim.txt"
  good=$(tail -n1 "$work/sim.txt")
  base="$work/sim/$good"
fi
cp -al "$base" "$work/data/$good"
printf 'base: %s\ningest:\n  require_camera_images: true\n' "$repo/configs/test.yaml" > "$work/config.yaml"

# --- helpers: a bad copy, and replacing one of its files without touching the good log ---
copy() { cp -al "$base" "$work/data/$1"; echo "$work/data/$1"; }
replace_with() {  # replace_with FILE < new content
  cat > "$1.new"; mv -f "$1.new" "$1"
}
first() { local files=("$@"); echo "${files[0]}"; }
sweep0() { first "$1"/sensors/lidar/*.feather; }
map_of() { first "$1"/map/log_map_archive_*.json; }
edit_map() {  # edit_map LOG PYTHON_STATEMENTS (m is the map JSON)
  local m; m=$(map_of "$1")
  python3 - "$m" "$2" <<'PY'
import json, os, sys
path, code = sys.argv[1], sys.argv[2]
m = json.load(open(path))
exec(code)
tmp = path + ".new"
json.dump(m, open(tmp, "w"))
os.replace(tmp, path)
PY
}
front="ring_front_center"

# --- the catalogue: NAME -> expected failing stage and a word of the one-line error ---
bad() { printf '%s\t%s\t%s\n' "$1" "$2" "$3" >> "$work/expected.tsv"; }

d=$(copy lidar_truncated); f=$(sweep0 "$d"); head -c 300 "$f" | replace_with "$f"
bad lidar_truncated ingest "sensors/lidar/"
d=$(copy lidar_zero_bytes); f=$(sweep0 "$d"); : | replace_with "$f"
bad lidar_zero_bytes ingest "sensors/lidar/"
d=$(copy lidar_nan_points); "$damage" feather-set "$(sweep0 "$d")" x 3 nan
bad lidar_nan_points ingest "non-finite x, y or z"
d=$(copy lidar_name_not_timestamp); f=$(sweep0 "$d"); mv "$f" "$d/sensors/lidar/sweep-one.feather"
bad lidar_name_not_timestamp ingest "sweep-one.feather"
d=$(copy lidar_folder_empty); rm -f "$d"/sensors/lidar/*.feather
bad lidar_folder_empty ingest "sensors/lidar"
d=$(copy camera_truncated); for f in "$d/sensors/cameras/$front"/*.jpg; do head -c "$(($(stat -c %s "$f") / 2))" "$f" | replace_with "$f"; done
bad camera_truncated ortho "corrupt JPEG data"
d=$(copy camera_zero_bytes); for f in "$d/sensors/cameras/$front"/*.jpg; do : | replace_with "$f"; done
bad camera_zero_bytes ingest "image file is empty"
d=$(copy camera_not_jpeg); for f in "$d/sensors/cameras/$front"/*.jpg; do echo "<html>not an image</html>" | replace_with "$f"; done
bad camera_not_jpeg ortho "not a JPEG"
d=$(copy camera_wrong_size); for f in "$d/sensors/cameras/$front"/*.jpg; do rm -f "$f"; "$damage" jpeg "$f" 320 240; done
bad camera_wrong_size ortho "image is 320x240"
d=$(copy camera_folder_missing); rm -rf "$d/sensors/cameras/ring_side_left"
bad camera_folder_missing ingest "ring_side_left"
d=$(copy poses_duplicate_timestamp); "$damage" feather-copy "$d/city_SE3_egovehicle.feather" timestamp_ns 4 5
bad poses_duplicate_timestamp ingest "is not after the previous row"
d=$(copy poses_out_of_order); "$damage" feather-swap "$d/city_SE3_egovehicle.feather" 4 5
bad poses_out_of_order ingest "is not after the previous row"
d=$(copy poses_absurd_1e12); "$damage" feather-add "$d/city_SE3_egovehicle.feather" tx_m 1e12
bad poses_absurd_1e12 ingest "not plausible"
d=$(copy poses_missing); rm -f "$d/city_SE3_egovehicle.feather"
bad poses_missing ingest "city_SE3_egovehicle.feather"
d=$(copy poses_cover_no_sweep); "$damage" feather-keep "$d/city_SE3_egovehicle.feather" 1
"$damage" feather-add "$d/city_SE3_egovehicle.feather" timestamp_ns -1e12  # 1000 s before the first sweep
bad poses_cover_no_sweep ingest "no LiDAR sweep has a pose"
tolerated_half=poses_cover_half
d=$(copy "$tolerated_half"); f="$d/city_SE3_egovehicle.feather"
"$damage" feather-keep "$f" 0.5
d=$(copy intrinsics_truncated); f="$d/calibration/intrinsics.feather"; head -c 200 "$f" | replace_with "$f"
bad intrinsics_truncated ingest "intrinsics.feather"
d=$(copy extrinsics_missing); rm -f "$d/calibration/egovehicle_SE3_sensor.feather"
bad extrinsics_missing ingest "egovehicle_SE3_sensor.feather"
d=$(copy map_malformed_json); f=$(map_of "$d"); head -c 1000 "$f" | replace_with "$f"
bad map_malformed_json ingest "log_map_archive"
d=$(copy map_no_lanes); edit_map "$d" 'm["lane_segments"] = {}'
bad map_no_lanes ingest "the map has no lane segments"
d=$(copy map_absurd_1e12); edit_map "$d" 'next(iter(m["lane_segments"].values()))["left_lane_boundary"][0]["x"] = 1e12'
bad map_absurd_1e12 ingest "not plausible"
d=$(copy map_two_archives); f=$(map_of "$d"); cp "$f" "$d/map/log_map_archive_second.json"
bad map_two_archives ingest "log_map_archive"
d=$(copy ground_height_truncated); f=$(first "$d"/map/*.npy); head -c 100 "$f" | replace_with "$f"
bad ground_height_truncated ingest ".npy"
d=$(copy sim2_malformed); f=$(first "$d"/map/*Sim2_city.json); echo '{"R": [1, 0' | replace_with "$f"
bad sim2_malformed ingest "Sim2_city.json"
d=$(copy symlink_loop); rm -rf "$d/sensors/cameras/ring_front_left"
ln -s loop_x "$d/sensors/cameras/ring_front_left"; ln -s ring_front_left "$d/sensors/cameras/loop_x"
bad symlink_loop ingest "ring_front_left: Too many levels of symbolic links"
mkdir -p "$work/data/log id with spaces"; cp -al "$base/." "$work/data/log id with spaces/"
tolerated_stray=stray_files
d=$(copy "$tolerated_stray"); echo "notes" > "$d/sensors/lidar/README.txt"
ln -s . "$d/sensors/cameras/$front/again"  # a harmless link loop: links are not followed
failing=$(wc -l < "$work/expected.tsv")
cases=$(( failing + 3 ))  # + the id with spaces, stray files, poses covering half
echo "catalogue: $failing logs that must fail, a log id with spaces, a log with stray files; and below: images.bad_image skip, an annotation file that names no known log"

# --- one corpus run over all of them ---
status=0
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/data" OUT="$work/out" CONFIG="$work/config.yaml" -j2 > "$work/run.txt" 2>&1 || status=$?
check "the corpus run with bad logs ends non-zero ($status) and says how many logs failed" bash -c "
  test $status -ne 0 && grep -qE '^\[corpus\] [0-9]+ log\(s\) failed|FAILED' '$work/run.txt'"
check "every bad log fails in the expected stage with one line naming the file and the problem" python3 - "$work" <<'PY'
import json, os, sys
work = sys.argv[1]
stage, text = {}, {}
for line in open(os.path.join(work, "expected.tsv")):
    log, st, tx = line.rstrip("\n").split("\t")
    stage[log], text[log] = st, tx
manifest = json.load(open(os.path.join(work, "out", "manifest.json")))
failed = {f["log_id"]: f["error"] for f in manifest["failed_logs"]}
run = open(os.path.join(work, "run.txt")).read()
ok = True
for log in sorted(stage):
    err = failed.get(log, "")
    rec_path = os.path.join(work, "out", log, stage[log], "record.json")
    rec = json.load(open(rec_path)) if os.path.exists(rec_path) else {}
    good = (text[log] in err and "\n" not in err and rec.get("status") == "failed"
            and text[log] in rec.get("error", "")
            and f"[corpus] {log} {stage[log]}: FAILED" in run)
    print(f"  {'ok  ' if good else 'BAD '}{log} [{stage[log]}]: {err or '(not failed)'}")
    ok = ok and good
sys.exit(0 if ok else 1)
PY
check "poses covering half the sweeps: the rest are counted in the ingest record and named in a warning, the log completes" python3 - "$work/out/$tolerated_half" "$work/run.txt" <<'PY'
import json, os, sys
summary = json.load(open(os.path.join(sys.argv[1], "ingest", "record.json")))["summary"]
print(f"  sweeps_without_pose {summary['sweeps_without_pose']} of {summary['sweeps']}, frames {summary['frames']}")
sys.exit(0 if 0 < summary["sweeps_without_pose"] < summary["sweeps"] and "are outside the poses" in open(sys.argv[2]).read()
         and os.path.exists(os.path.join(sys.argv[1], "egoview", "record.json")) else 1)
PY
check "the good log and the log with stray files are complete" python3 - "$work/out/manifest.json" "$good" "$tolerated_stray" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
logs = {l["log_id"]: l for l in m["logs"]}
for log in sys.argv[2:]:
    print(f"  {log}: {logs.get(log, {}).get('status')}, {logs.get(log, {}).get('samples')} samples")
sys.exit(0 if all(logs.get(l, {}).get("status") == "ok" and logs[l]["samples"] > 0 for l in sys.argv[2:]) else 1)
PY
check "the stray file is named in a warning" grep -q "README.txt" "$work/run.txt"
check "a log id with spaces is named and left out, the others go on" bash -c "
  grep -q \"list-logs.sh: $work/data/log id with spaces: not a valid log id\" '$work/run.txt' &&
  ! grep -q '\"log id with spaces\"' '$work/out/manifest.json'"
mkdir -p "$work/unpacked"
for s in "$work/out/shards/"*.tar; do tar -xf "$s" -C "$work/unpacked"; done
check "every image in every shard decodes in full" "$damage" check-images "$work/unpacked"
check "the shards verify (tar, JSON, sha256)" python3 scripts/verify_corpus.py "$work/out" --quiet

# --- images.bad_image: skip: the truncated front camera is left out and counted ---
mkdir -p "$work/data_skip"
cp -al "$work/data/$good" "$work/data/camera_truncated" "$work/data_skip/"
cp "$work/config.yaml" "$work/skip.yaml"; printf 'images:\n  bad_image: skip\n' >> "$work/skip.yaml"
status=0
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/data_skip" OUT="$work/out_skip" CONFIG="$work/skip.yaml" -j2 > "$work/run_skip.txt" 2>&1 || status=$?
check "with images.bad_image: skip the run succeeds (status $status)" test "$status" -eq 0
check "... the bad images are counted in the ortho and egoview records, their ego-view frames left out" python3 - "$work/out_skip/camera_truncated" "$work/out_skip/manifest.json" <<'PY'
import json, os, sys
d = sys.argv[1]
ortho = json.load(open(os.path.join(d, "ortho", "record.json")))["summary"]
ego = json.load(open(os.path.join(d, "egoview", "record.json")))["summary"]
frames = json.load(open(os.path.join(d, "egoview", "frames.json")))["frames"]
skipped = [f for f in frames if f["status"] == "skipped" and f["reason"].startswith("bad camera image: corrupt JPEG data")]
print(f"  ortho images_bad {ortho.get('images_bad')}, egoview images_bad {ego.get('images_bad')}, "
      f"ego frames skipped for a bad image {len(skipped)} of {len(frames)}")
no_copy = not any(n.endswith(".ego_sensor.jpg") for n in os.listdir(os.path.join(d, "egoview")))
m = json.load(open(sys.argv[2]))
log = next(l for l in m["logs"] if l["log_id"] == "camera_truncated")
sys.exit(0 if ortho.get("images_bad", 0) > 0 and ego.get("images_bad") == len(skipped) == len(frames)
         and no_copy and ortho["bad_images"][0]["error"].startswith("corrupt JPEG data")
         and log["status"] == "ok" else 1)
PY
# The truncated front-camera images the test made (every one of the log), and which of them
# each stage reads: ortho the images its casts use (its record lists them), egoview one per frame.
truncated=$(ls "$work/data/camera_truncated/sensors/cameras/$front/" | grep -c '\.jpg$')
check "... the shard record and the manifest count them per stage and for the corpus ($truncated truncated images made)" \
  python3 - "$work/out_skip" camera_truncated "$good" "$truncated" "$front" <<'PY'
import json, os, sys
out, log_id, good, truncated, front = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5]
rec = lambda stage: json.load(open(os.path.join(out, log_id, stage, "record.json")))["summary"]
ortho, ego = rec("ortho"), rec("egoview")
ego_frames = json.load(open(os.path.join(out, log_id, "egoview", "frames.json")))["frames"]
shard_log = json.load(open(os.path.join(out, log_id, "shard", "shards.json")))["log"]
m = json.load(open(os.path.join(out, "manifest.json")))
logs = {l["log_id"]: l for l in m["logs"]}
entry, total = logs[log_id]["bad_images"], m["counts"]["bad_images"]
print(f"  shard record: {shard_log['bad_images']['skipped']} skipped "
      f"(ortho {entry['stages']['ortho']['images']}, egoview {entry['stages']['egoview']['images']}); "
      f"manifest totals {total}; ego frames {len(ego_frames)}")
ok = shard_log["bad_images"] == entry  # the manifest's log entry is the shard record's
# Every front image is truncated: the egoview left out one per frame, ortho every one it read.
ok = ok and entry["stages"]["egoview"]["images"] == len(ego_frames) == ego["images_bad"] > 0
# ortho: exactly the front images it read (its record's inputs), each one a truncated file.
ortho_read = [i["path"] for i in json.load(open(os.path.join(out, log_id, "ortho", "record.json")))["inputs"]
              if i["path"].startswith(f"sensors/cameras/{front}/")]
print(f"  ortho read {len(ortho_read)} of the {truncated} truncated front images")
ok = ok and entry["stages"]["ortho"]["images"] == ortho["images_bad"] == len(ortho_read) > 0
ok = ok and len(ortho_read) <= truncated
ok = ok and entry["skipped"] == ortho["images_bad"] + ego["images_bad"]
listed = entry["stages"]["ortho"]["listed"]
ok = ok and len(listed) == min(10, ortho["images_bad"]) and listed == [
    {"path": b["path"], "error": b["error"]} for b in ortho["bad_images"][:10]]
ok = ok and all(l["path"].startswith(f"sensors/cameras/{front}/") and l["error"].startswith("corrupt JPEG data")
                and "\n" not in l["error"] for l in listed + entry["stages"]["egoview"]["listed"])
# The distinct files named are truncated files the test made.
named = {l["path"] for l in listed + entry["stages"]["egoview"]["listed"]}
ok = ok and all(os.path.exists(os.path.join(os.path.dirname(out), "data_skip", log_id, p)) for p in named)
ok = ok and logs[good]["bad_images"] == {"skipped": 0, "stages": {"ortho": {"images": 0, "listed": []},
                                                                  "egoview": {"images": 0, "listed": []}}}
ok = ok and total == {"skipped": entry["skipped"], "logs": 1,
                      "per_stage": {"ortho": ortho["images_bad"], "egoview": ego["images_bad"]}}
sys.exit(0 if ok else 1)
PY
check "... the corpus summary of tbv-manifest names the total" grep -qE "bad camera images left out \(images.bad_image: skip\): [1-9][0-9]* in 1 log\(s\)" "$work/run_skip.txt"
rm -rf "$work/unpacked"; mkdir -p "$work/unpacked"
for s in "$work/out_skip/shards/"*.tar; do tar -xf "$s" -C "$work/unpacked"; done
check "... and no ego-view sample of that log reaches a shard, every image in the shards decodes" bash -c "
  ! compgen -G '$work/unpacked/camera_truncated/*ego_sensor.jpg' > /dev/null && '$damage' check-images '$work/unpacked' > /dev/null"
cases=$((cases + 1))

# --- an annotation file that names no known log ---
echo '[{"log_id": "no-such-log", "events": []}]' > "$work/annotations.json"
cp "$work/config.yaml" "$work/ann.yaml"; printf 'labels:\n  annotations: %s\n' "$work/annotations.json" >> "$work/ann.yaml"
"$bin/tbv-ingest" --config "$work/ann.yaml" --out "$work/out_ann" -q "$work/data/$good"
status=0
"$bin/tbv-rasterize" --config "$work/ann.yaml" --out "$work/out_ann" -q "$work/data/$good" > "$work/ann.txt" 2>&1 || status=$?
check "an annotation file that names no known log: one warning naming the file, the log ok without labels (status $status)" bash -c "
  test $status -eq 0 && grep -q '$work/annotations.json: does not list this log' '$work/ann.txt' &&
  test ! -e '$work/out_ann/$good/rasterize/labels.json'"
cases=$((cases + 1))

echo "$cases cases; $pass passed, $failures failed"
trap - ERR
[[ $failures -eq 0 ]]
