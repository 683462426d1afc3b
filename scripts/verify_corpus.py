#!/usr/bin/env python3
"""Verifies a tbvgen corpus with the Python standard library only.

    scripts/verify_corpus.py OUT [--quiet]

Checks that every shard listed in OUT/manifest.json exists with the listed size and sha256, that
no unlisted .tar lies beside them, and reads every shard with `tarfile`: members are grouped by
sample key (WebDataset: the path without its extensions), every BEV sample (<ts>__<variant>) has
exactly .json, .map.png, .sensor.jpg and .valid.png and every ego-view sample
(<ts>__ego__<variant>) exactly .json, .ego_map.png and .ego_sensor.jpg, its JSON names the same
key, log, view, variant and class, and the per-shard sample counts and the manifest's totals
(overall and per view) add up. Exit 0 when all checks pass.
"""
import hashlib
import json
import os
import sys
import tarfile

EXPECTED_SUFFIXES = {"bev": {".json", ".map.png", ".sensor.jpg", ".valid.png"},
                     "egoview": {".json", ".ego_map.png", ".ego_sensor.jpg"}}
CLASS_INDEX = {"no_change": 0, "delete_crosswalk": 1, "insert_crosswalk": 2, "change_lane_marking_color": 3,
               "delete_lane_marking": 4, "add_bike_lane": 5, "change_lane_boundary_dash_solid": 6}


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def split_member(name):
    """(key, suffix): WebDataset's rule, the suffix starts at the first '.' of the base name."""
    directory, _, base = name.rpartition("/")
    stem, dot, rest = base.partition(".")
    key = (directory + "/" if directory else "") + stem
    return key, dot + rest


def check_shard(path, errors, view_totals):
    """Checks one shard; adds its samples per view to view_totals and returns its sample count."""
    samples = {}
    order = []
    with tarfile.open(path) as tar:
        for member in tar.getmembers():
            if not member.isfile():
                errors.append(f"{path}: {member.name} is not a regular file")
                continue
            if member.uid != 0 or member.gid != 0 or member.uname or member.gname:
                errors.append(f"{path}: {member.name} has owner information")
            key, suffix = split_member(member.name)
            if key not in samples:
                if key in order:
                    errors.append(f"{path}: members of {key} are not consecutive")
                samples[key] = {}
                order.append(key)
            samples[key][suffix] = tar.extractfile(member).read()
    for key in order:
        members = samples[key]
        log_id, _, rest = key.partition("/")
        ts, _, variant = rest.partition("__")
        view = "bev"
        if variant.startswith("ego__"):
            view, variant = "egoview", variant[len("ego__"):]
        view_totals[view] = view_totals.get(view, 0) + 1
        if set(members) != EXPECTED_SUFFIXES[view]:
            errors.append(f"{path}: {view} sample {key} has members {sorted(members)}")
            continue
        meta = json.loads(members[".json"])
        if meta.get("key") != key or meta.get("log_id") != log_id or str(meta.get("timestamp_ns")) != ts:
            errors.append(f"{path}: sample {key}: JSON names {meta.get('key')}")
        if meta.get("viewpoint") != view:
            errors.append(f"{path}: sample {key}: JSON says viewpoint {meta.get('viewpoint')}")
        if meta.get("variant") != variant or meta.get("class_index") != CLASS_INDEX.get(variant):
            errors.append(f"{path}: sample {key}: variant/class {meta.get('variant')}/{meta.get('class_index')}")
        if variant != "no_change" and (meta.get("is_match") or "sidecar" not in meta):
            errors.append(f"{path}: negative {key} must have is_match false and a sidecar")
        pngs = [m for m in members if m.endswith(".png")]
        jpegs = [m for m in members if m.endswith(".jpg")]
        if not all(members[m].startswith(b"\x89PNG") for m in pngs):
            errors.append(f"{path}: sample {key}: a .png member is not a PNG")
        if not all(members[m].startswith(b"\xff\xd8") for m in jpegs):
            errors.append(f"{path}: sample {key}: a .jpg member is not a JPEG")
    return len(order)


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip())
        return 2
    out = argv[1]
    quiet = "--quiet" in argv
    manifest = json.load(open(os.path.join(out, "manifest.json")))
    shard_dir = os.path.join(out, manifest["shard_dir"])
    errors = []
    listed = {s["name"] for s in manifest["shards"]}
    for name in sorted(os.listdir(shard_dir)):
        if name.endswith(".tar") and name not in listed:
            errors.append(f"{shard_dir}/{name} is not in the manifest")
    total = 0
    view_totals = {}  # view -> samples seen in all shards
    for shard in manifest["shards"]:
        path = os.path.join(shard_dir, shard["name"])
        if not os.path.exists(path):
            errors.append(f"{path} is missing")
            continue
        if os.path.getsize(path) != shard["bytes"]:
            errors.append(f"{path}: {os.path.getsize(path)} bytes, manifest says {shard['bytes']}")
        if sha256_of(path) != shard["sha256"]:
            errors.append(f"{path}: sha256 differs from the manifest")
        n = check_shard(path, errors, view_totals)
        if n != shard["samples"]:
            errors.append(f"{path}: {n} samples, manifest says {shard['samples']}")
        total += n
    if total != manifest["counts"]["samples"]:
        errors.append(f"{total} samples in the shards, manifest counts {manifest['counts']['samples']}")
    for view, counts in manifest["counts"]["views"].items():
        if view_totals.get(view, 0) != counts["samples"]:
            errors.append(f"{view_totals.get(view, 0)} {view} samples in the shards, manifest counts {counts['samples']}")
    for e in errors:
        print("ERROR:", e)
    if not quiet:
        per_view = ", ".join(f"{v} {n}" for v, n in sorted(view_totals.items()))
        print(f"{len(manifest['shards'])} shard(s), {total} samples ({per_view}), {len(errors)} error(s)")
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
