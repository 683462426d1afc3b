# The configuration of `make demo`: configs/default.yaml with the overrides below.
base: default.yaml

shard:
  # Small shards, so the demo shows several.
  max_samples_per_shard: 50
