#!/usr/bin/env bash
# End-to-end test of corpus regeneration through the Makefile, on simulated logs:
#   1. an uninterrupted `make corpus -j2` (reference result);
#   2. a second run does nothing and says so;
#   3. kill -9 at random points (KILLS times, default 5) then a resume -> byte-identical corpus;
#      then the same inside the shard step alone: only the logs whose shard step had not
#      finished are redone (kill_anywhere_test.sh aims kills at every stage and the merge);
#   4. -j1 with one thread per stage -> byte-identical corpus;
#   4b. adding a log, changing one log's inputs, removing a log rewrite only that log's shards:
#      every other shard keeps its bytes and its inode; a removed log's shards are deleted;
#   5. viewpoint both packs BEV and ego-view samples (and tbv-report draws a row of each per
#      frame); viewpoint egoview skips the BEV stages
#      and packs ego-view samples only; switching back re-runs nothing and gives the same corpus;
#   6. a changed perturb value re-runs exactly perturb, egoview and shard; a changed shard
#      section re-runs exactly shard, and shards whose bytes do not change keep their inodes; a
#      rebuilt rasterize binary re-runs exactly rasterize and shard (same bytes, same inodes);
#   7. bad logs (truncated feather, missing camera, malformed map) fail with one-line reasons
#      in the manifest while every other log is complete.
# Usage: corpus_test.sh BUILD_DIR [WORK_DIR]     (KILLS=N for more kill points: make stress)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: corpus_test.sh BUILD_DIR [WORK_DIR]}" && pwd)
work=${2:-$build/test-scratch/corpus_test}
kills=${KILLS:-5}
bin="$build/bin"
rm -rf "$work"; mkdir -p "$work"
cd "$repo"
# Any command that stops the script (set -e) says where, so no failure is silent.
trap 'echo "FAIL: corpus_test.sh stopped at line $LINENO (exit $?): $BASH_COMMAND"' ERR

source "$repo/tests/e2e/corpus_lib.sh"  # check, same_corpus, simulate_corpus_inputs
corpus() {  # corpus OUT [make args...]     (LOGS: $CORPUS_LOGS, default the two simulated logs)
  local out=$1; shift
  make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="${CORPUS_LOGS:-$work/logs}" OUT="$out" CONFIG="$work/config.yaml" "$@"
}
shard_files() {  # shard_files OUT: "name inode sha256" of every shard, sorted by name
  local f
  for f in "$1"/shards/*.tar; do
    [[ -e "$f" ]] && printf '%s %s %s\n' "${f##*/}" "$(stat -c %i "$f")" "$(sha256sum < "$f" | cut -d' ' -f1)"
  done | sort
}
kept_files() {  # kept_files BEFORE AFTER LOG_ID...: every shard of BEFORE not of LOG_IDs is in AFTER unchanged
  local before=$1 after=$2; shift 2
  local pattern missing
  pattern=$(printf '^%s-[0-9]+\\.tar |' "$@"); pattern=${pattern% |}
  missing=$(grep -vE "$pattern" <<< "$before" | grep -vxF -f <(printf '%s\n' "$after") || true)
  [[ -z "$missing" ]] || { echo "  changed or gone (name inode sha256 before):"; sed 's/^/    /' <<< "$missing"; return 1; }
}
ran_stages() {  # ran_stages OUTPUT_FILE: the stages that ran ("ok"), sorted, on one line
  grep -oE '^\[corpus\] [^ ]+ [a-z]+: ok' "$1" | awk '{print $3}' | sort -u | tr -d ':' | xargs || true
}

# --- inputs: two short procedural logs, the test config ---
# Shards of at most 2.5 MB: each log has several (<log_id>-000.tar, -001.tar ...).
simulate_corpus_inputs

# 1. reference run (its duration bounds the kill points of step 3)
SECONDS=0
corpus "$work/A" -j2 > "$work/run_a.txt" 2>&1 || { cat "$work/run_a.txt"; echo "FAIL: reference corpus run"; exit 1; }
full=$SECONDS
check "reference corpus has a manifest and shards" test -s "$work/A/manifest.json" -a -n "$(ls "$work/A/shards")"
check "each log has its own shards, more than one at this shard size" python3 - "$work/A/manifest.json" "$log1" "$log2" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
for log in sys.argv[2:]:
    names = [s["name"] for s in m["shards"] if s["log_id"] == log]
    print(f"  {log}: {names}")
    if len(names) < 2 or names != [f"{log}-{i:03d}.tar" for i in range(len(names))]:
        sys.exit(1)
sys.exit(0 if m["format"] == "tbvgen.corpus_manifest/3" and all(s["bytes"] <= 2500000 or s["samples"] == 1 for s in m["shards"]) else 1)
PY
check "manifest lists both logs as ok" python3 - "$work/A/manifest.json" "$log1" "$log2" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
ok = {l["log_id"] for l in m["logs"] if l["status"] == "ok"}
sys.exit(0 if set(sys.argv[2:]) <= ok and not m["failed_logs"] and m["counts"]["samples"] > 0 else 1)
PY

check "python tarfile reads every shard: grouping, JSON, sha256 of every shard" \
  python3 scripts/verify_corpus.py "$work/A" --quiet
check "a tampered shard is detected" bash -c "cp -r '$work/A' '$work/tampered' && \
  shards=('$work/tampered/shards/'*.tar) && printf x >> \"\${shards[0]}\" && \
  ! python3 scripts/verify_corpus.py '$work/tampered' --quiet > /dev/null"
rm -rf "$work/tampered"

# 2. a re-run does nothing and says so
corpus "$work/A" -j2 > "$work/run_a2.txt" 2>&1
check "re-run after success runs no stage" bash -c "! grep -E ': ok \(' '$work/run_a2.txt' && grep -q 'up to date' '$work/run_a2.txt'"

# 3. kill -9 at random points, then resume
[[ $full -ge 2 ]] || full=2
RANDOM=7  # reproducible kill points
for i in $(seq 1 "$kills"); do
  delay_ms=$(( (RANDOM % (full * 1000 - 200)) + 100 ))
  setsid bash -c "cd '$repo' && make --no-print-directory -s corpus BUILD='$build' SKIP_BUILD=1 LOGS='$work/logs' OUT='$work/B' CONFIG='$work/config.yaml' -j2" > /dev/null 2>&1 &
  pid=$!
  sleep "$(awk -v ms="$delay_ms" 'BEGIN { printf "%.3f", ms / 1000 }')"
  kill -9 -- "-$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  echo "killed run $i after ${delay_ms} ms"
done
corpus "$work/B" -j2 > "$work/run_b.txt" 2>&1 || { echo "  resume run failed:"; tail -n 20 "$work/run_b.txt" | sed 's/^/    /'; }
check "resumed corpus after $kills kill -9 is byte-identical" same_corpus "$work/A" "$work/B"

# 3b. kill -9 inside the shard step: only the shard steps (and the merge) are left to run
forget_shards() { rm -rf "$1"/*/shard "$1"/*/.tbv/shard.stamp "$1/shards" "$1/manifest.json"; }
forget_shards "$work/B"
start_ms=$(date +%s%3N)
corpus "$work/B" -j2 > /dev/null 2>&1
shard_ms=$(( $(date +%s%3N) - start_ms ))
[[ $shard_ms -ge 300 ]] || shard_ms=300
forget_shards "$work/B"
for i in $(seq 1 "$kills"); do
  delay_ms=$(( (RANDOM % shard_ms) + 20 ))
  setsid bash -c "cd '$repo' && make --no-print-directory -s corpus BUILD='$build' SKIP_BUILD=1 LOGS='$work/logs' OUT='$work/B' CONFIG='$work/config.yaml' -j2" > /dev/null 2>&1 &
  pid=$!
  sleep "$(awk -v ms="$delay_ms" 'BEGIN { printf "%.3f", ms / 1000 }')"
  kill -9 -- "-$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  echo "killed shard step $i after ${delay_ms} ms (of ${shard_ms} ms)"
done
finished=$(for l in "$log1" "$log2"; do [[ -f "$work/B/$l/.tbv/shard.stamp" ]] && echo "$l"; done | xargs || true)
corpus "$work/B" -j2 > "$work/run_b2.txt" 2>&1 || true
redone=$(grep -oE '^\[corpus\] [^ ]+ shard: ok' "$work/run_b2.txt" | awk '{print $2}' | sort | xargs || true)
expected=$(for l in "$log1" "$log2"; do [[ " $finished " == *" $l "* ]] || echo "$l"; done | sort | xargs || true)
check "after kill -9 in the shard step only unfinished logs are redone (finished: '$finished', redone: '$redone')" \
  test "$redone" = "$expected"
check "resumed corpus after $kills kill -9 in the shard step is byte-identical" same_corpus "$work/A" "$work/B"

# 4. -j1 and one thread per stage
TBV_THREADS=1 corpus "$work/C" -j1 > "$work/run_c.txt" 2>&1 || true
check "-j1 / 1 thread corpus is byte-identical to -j2 / all threads" same_corpus "$work/A" "$work/C"

# 4b. per-log incrementality on B (A's corpus): add a log, change its inputs, remove it again
"$bin/tbv-simulate" --out "$work/extra" --seed 13 --duration "${SIM_SECONDS:-2}" > "$work/sim3.txt"
log3=$(tail -n1 "$work/sim3.txt")
printf '%s\n' "$work/logs/$log1" "$work/logs/$log2" "$work/extra/$log3" > "$work/three.txt"
printf '%s\n' "$work/logs/$log1" "$work/logs/$log2" > "$work/two.txt"
before=$(shard_files "$work/B")
CORPUS_LOGS="$work/three.txt" corpus "$work/B" -j2 > "$work/run_add.txt" 2>&1 || true
after_add=$(shard_files "$work/B")
check "adding a log keeps every other shard's bytes and inode" kept_files "$before" "$after_add" "$log3"
check "the added log has its shards in the verified manifest" bash -c "
  grep -q '^$log3-000.tar ' <<< '$after_add' && python3 scripts/verify_corpus.py '$work/B' --quiet &&
  python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); sys.exit(0 if m[\"counts\"][\"logs_ok\"] == 3 else 1)' '$work/B/manifest.json'"
check "adding a log runs the chain of that log only (ran for: $(grep -oE '^\[corpus\] [^ ]+ [a-z]+: ok' "$work/run_add.txt" | awk '{print $2}' | sort -u | xargs))" \
  test "$(grep -oE '^\[corpus\] [^ ]+ [a-z]+: ok' "$work/run_add.txt" | awk '{print $2}' | sort -u | xargs)" = "$log3"
# Every front-centre image becomes the first one: the log's ortho and ego-view outputs change.
front=("$work/extra/$log3/sensors/cameras/ring_front_center/"*.jpg)
for f in "${front[@]:1}"; do cp "${front[0]}" "$f"; done
CORPUS_LOGS="$work/three.txt" corpus "$work/B" -j2 > "$work/run_change.txt" 2>&1 || true
after_change=$(shard_files "$work/B")
check "changing one log's inputs keeps every other shard's bytes and inode" kept_files "$after_add" "$after_change" "$log3"
check "changing one log's inputs rewrites that log's shards" \
  bash -c "! grep -qxF -f <(grep '^$log3-000.tar ' <<< '$after_add') <<< '$after_change' && grep -q '^$log3-000.tar ' <<< '$after_change'"
CORPUS_LOGS="$work/two.txt" corpus "$work/B" -j2 > "$work/run_remove.txt" 2>&1 || true
after_remove=$(shard_files "$work/B")
check "removing a log keeps every other shard's bytes and inode" kept_files "$after_change" "$after_remove" "$log3"
check "removing a log deletes its shards" bash -c "! grep -q '^$log3-' <<< '$after_remove' && ! compgen -G '$work/B/shards/$log3-*' > /dev/null"
check "after removing the added log the corpus is A's again, byte for byte" same_corpus "$work/A" "$work/B"
check "inodes: the two logs' shards are the very files of before the added log" test "$before" = "$after_remove"

# 5. the viewpoint: both views are packed; egoview alone skips the BEV stages; back to both
check "both views are in the shards, each sample with its own members" python3 - "$work/A/manifest.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
views = m["counts"]["views"]
print("  samples per view:", {v: c["samples"] for v, c in views.items()})
ok = m["viewpoint"] == "both" and views["bev"]["samples"] > 0 and views["egoview"]["samples"] > 0
ok = ok and views["egoview"]["examples_per_variant"].get("no_change", 0) == views["egoview"]["frames"]
ok = ok and views["bev"]["samples"] == views["bev"]["frames"] == m["counts"]["frames"]
ok = ok and m["counts"]["examples"] == sum(v["examples"] for v in views.values()) > m["counts"]["samples"]
sys.exit(0 if ok else 1)
PY
check "tbv-report: a BEV row and an ego-view row per frame, the ego yields in index.html" bash -c "
  '$bin/tbv-report' --out '$work/A' --frames 2 --tile-px 100 > /dev/null 2>&1 && python3 - '$work/A/report' <<'PY'
import struct, sys
png = open(sys.argv[1] + '/contact_sheet.png', 'rb').read(32)
width, height = struct.unpack('>II', png[16:24])
ego_row = round(100 * 2048 / 1550)  # the simulated front camera is 1550 x 2048, as TbV's
html = open(sys.argv[1] + '/index.html').read()
print(f'  contact sheet {width} x {height} (expected 900 x {2 * (100 + ego_row)})')
sys.exit(0 if (width, height) == (900, 2 * (100 + ego_row)) and 'egoview no_change' in html else 1)
PY"
cp "$work/config.yaml" "$work/ego_only.yaml"; echo "viewpoint: egoview" >> "$work/ego_only.yaml"
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/logs" OUT="$work/A" CONFIG="$work/ego_only.yaml" -j2 > "$work/run_ego.txt" 2>&1 || true
ran=$(ran_stages "$work/run_ego.txt")
skipped=$(grep -oE '^\[corpus\] [^ ]+ [a-z]+: not needed' "$work/run_ego.txt" | awk '{print $3}' | sort -u | tr -d ':' | xargs)
check "viewpoint egoview re-runs only shard (the rest is current) and skips the BEV stages (ran: '$ran', not needed: $skipped)" \
  test "$ran" = "shard" -a "$skipped" = "groundmesh ortho perturb rasterize"
check "viewpoint egoview packs only ego-view samples" python3 - "$work/A/manifest.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
sys.exit(0 if m["viewpoint"] == "egoview" and list(m["counts"]["views"]) == ["egoview"] else 1)
PY
check "the ego-only corpus verifies" python3 scripts/verify_corpus.py "$work/A" --quiet
corpus "$work/A" -j2 > "$work/run_both.txt" 2>&1 || true
ran=$(ran_stages "$work/run_both.txt")
check "back to viewpoint both: only shard re-runs, the corpus is the first one again (ran: '$ran')" \
  bash -c "test '$ran' = shard && cmp -s '$work/A/manifest.json' '$work/C/manifest.json'"

# 6. staleness: a config value, then a rebuilt binary
printf 'perturb:\n  max_attempts: 99\n' >> "$work/config.yaml"
corpus "$work/A" -j2 > "$work/run_cfg.txt" 2>&1 || true
ran=$(ran_stages "$work/run_cfg.txt")
# The ego-view stage draws the same six changes, so it reads the perturb section too.
check "changed perturb.max_attempts re-runs exactly perturb, egoview and shard (ran: $ran)" test "$ran" = "egoview perturb shard"
before=$(shard_files "$work/A")
sed -i 's/max_bytes_per_shard: 2500000/max_bytes_per_shard: 2500001/' "$work/config.yaml"
corpus "$work/A" -j2 > "$work/run_shard_cfg.txt" 2>&1 || true
ran=$(ran_stages "$work/run_shard_cfg.txt")
check "a changed shard section re-runs exactly shard (ran: $ran)" test "$ran" = "shard"
check "shards whose bytes do not change keep their inodes" test "$before" = "$(shard_files "$work/A")"
cp -r "$bin" "$work/bin2"
printf 'rebuilt' >> "$work/bin2/tbv-rasterize"   # a different binary that still runs
TBV_BIN_DIR="$work/bin2" corpus "$work/A" -j2 > "$work/run_bin.txt" 2>&1 || true
ran=$(ran_stages "$work/run_bin.txt")
check "a rebuilt tbv-rasterize re-runs exactly rasterize and shard (ran: $ran)" test "$ran" = "rasterize shard"
check "the same maps give the same shards: same bytes, same inodes" test "$before" = "$(shard_files "$work/A")"

# 7. bad logs beside good ones
mkdir -p "$work/badlogs"
for l in "$log1" "$log2"; do cp -r "$work/logs/$l" "$work/badlogs/"; done
cp -r "$work/logs/$log1" "$work/badlogs/trunc_feather_log"
# A glob, not `ls | head`: with pipefail, ls dies of SIGPIPE when head stops reading early (its
# listing of 40 sweeps is longer than one pipe write), which stopped this script now and then.
sweeps=("$work/badlogs/trunc_feather_log/sensors/lidar/"*.feather)
f=${sweeps[0]}; head -c 300 "$f" > "$f.tmp" && mv "$f.tmp" "$f"
cp -r "$work/logs/$log1" "$work/badlogs/missing_camera_log"
rm -rf "$work/badlogs/missing_camera_log/sensors/cameras/ring_side_left"
cp -r "$work/logs/$log1" "$work/badlogs/bad_map_log"
m=$(ls "$work/badlogs/bad_map_log/map/"log_map_archive_*.json); head -c 1000 "$m" > "$m.tmp" && mv "$m.tmp" "$m"
status=0
make --no-print-directory -s corpus BUILD="$build" SKIP_BUILD=1 LOGS="$work/badlogs" OUT="$work/D" CONFIG="$work/config.yaml" -j2 > "$work/run_d.txt" 2>&1 || status=$?
check "corpus with bad logs exits non-zero (status $status)" test "$status" -ne 0
check "bad logs are failed with one-line reasons, good logs complete" python3 - "$work/D/manifest.json" "$log1" "$log2" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
status = {l["log_id"]: l for l in m["logs"]}
failed = {f["log_id"]: f["error"] for f in m["failed_logs"]}
want_failed = {"trunc_feather_log": ".feather", "missing_camera_log": "ring_side_left", "bad_map_log": "log_map_archive"}
ok = all(status[g]["status"] == "ok" and status[g]["samples"] > 0 for g in sys.argv[2:])
for log, needle in want_failed.items():
    err = failed.get(log, "")
    print(f"  {log}: {err}")
    ok = ok and needle in err and "\n" not in err
sys.exit(0 if ok else 1)
PY

echo "$pass passed, $failures failed"
trap - ERR
[[ $failures -eq 0 ]]
