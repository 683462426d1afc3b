# Shared by the corpus e2e tests (corpus_test.sh, kill_anywhere_test.sh): source it after
# setting repo, build, work and bin.

pass=0; failures=0
check() {  # check "description" command...
  local what=$1; shift
  if "$@"; then echo "PASS: $what"; pass=$((pass + 1)); else echo "FAIL: $what"; failures=$((failures + 1)); fi
}
same_corpus() {  # same_corpus A B: identical manifest and shards; on a difference, say where
  if cmp -s "$1/manifest.json" "$2/manifest.json" && diff -rq "$1/shards" "$2/shards" > /dev/null; then return 0; fi
  echo "  corpora differ ($1 vs $2):"
  diff -rq "$1/shards" "$2/shards" | head -n 5 | sed 's/^/    /'
  diff <(python3 -m json.tool "$1/manifest.json") <(python3 -m json.tool "$2/manifest.json") | head -n 20 | sed 's/^/    /'
  return 1
}
# simulate_corpus_inputs: two short procedural logs in $work/logs (seeds 11 and 12, SIM_SECONDS
# long, default 4), their ids in log1 and log2, and the test config $work/config.yaml: camera
# images required, shards of at most 2.5 MB (each log has several).
simulate_corpus_inputs() {
  "$bin/tbv-simulate" --out "$work/logs" --seed 11 --duration "${SIM_SECONDS:-4}" > "$work/sim1.txt"
  "$bin/tbv-simulate" --out "$work/logs" --seed 12 --duration "${SIM_SECONDS:-4}" > "$work/sim2.txt"
  log1=$(tail -n1 "$work/sim1.txt"); log2=$(tail -n1 "$work/sim2.txt")
  printf 'base: %s\ningest:\n  require_camera_images: true\nshard:\n  max_bytes_per_shard: 2500000\n' \
    "$repo/configs/test.yaml" > "$work/config.yaml"
}
