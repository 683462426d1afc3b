#!/usr/bin/env python3
"""Verifies a tbvgen corpus with the Python standard library only.

    scripts/verify_corpus.py OUT [--quiet] [--bytes] [--allow-unlisted]

Checks that OUT/manifest.json is a tbvgen.corpus_manifest/3, that every shard it lists exists
with the listed size and sha256 and no unlisted .tar lies beside them, and reads every shard
with `tarfile`: members are grouped by sample key (WebDataset: the path without its
extensions), keys are <log_id>/<ts>__bev or <log_id>/<ts>__ego of the shard's own log, members of
a sample are consecutive, a BEV sample has exactly .json, .sensor.jpg (or .sensor.png with
ortho.output_format: png), .valid.png and one
.map.<variant>.png per entry of its JSON's "variants" (an ego-view sample the same without
.valid.png), the variants are in class-index order starting with no_change, negatives carry a
sidecar and is_match false, every image member is a PNG or JPEG by its magic bytes, and the
per-shard sample counts and the manifest's totals (samples and examples, overall, per view and
per variant) add up. Exit 0 when all checks pass. --bytes also prints the shard bytes per frame:
all shards over the corpus frames, and per view the tar bytes of its samples (headers and
padding included) over the frames of that view. --allow-unlisted accepts unlisted .tar files
beside the listed ones (what a run killed between the manifest's write and the removal of the
shards it no longer lists leaves; the next tbv-manifest removes them).
"""
import hashlib
import json
import os
import sys
import tarfile

VIEW_OF_SUFFIX = {"__bev": "bev", "__ego": "egoview"}
IMAGES = {"bev": {".sensor.jpg", ".valid.png"}, "egoview": {".sensor.jpg"}}
# ortho.output_format: png gives the BEV sample a .sensor.png instead (the member keeps the
# extension tbv-ortho wrote).
PNG_BEV_IMAGES = {".sensor.png", ".valid.png"}


def _corpus_module():
    """python/tbvgen/corpus.py (standard library only), loaded from its file: the package's
    __init__ imports torch, which this script does not need."""
    import importlib.util
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "tbvgen", "corpus.py")
    spec = importlib.util.spec_from_file_location("tbvgen_corpus", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


CLASS_INDEX = _corpus_module().CLASS_INDEX  # the variant names in class-index order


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


def check_sample(where, key, members, shard_log_id, errors, totals):
    """Checks one sample's members and JSON; counts it in totals[view]."""
    log_id, _, rest = key.partition("/")
    ts, sep, view_suffix = rest.partition("__")
    view = VIEW_OF_SUFFIX.get(sep + view_suffix)
    if view is None or log_id != shard_log_id or not ts.isdigit():
        errors.append(f"{where}: sample key {key} is not <{shard_log_id}>/<ts>__bev or __ego")
        return
    if ".json" not in members:
        errors.append(f"{where}: sample {key} has no .json")
        return
    meta = json.loads(members[".json"])
    if meta.get("key") != key or meta.get("log_id") != log_id or str(meta.get("timestamp_ns")) != ts:
        errors.append(f"{where}: sample {key}: JSON names {meta.get('key')}")
    if meta.get("viewpoint") != view:
        errors.append(f"{where}: sample {key}: JSON says viewpoint {meta.get('viewpoint')}")
    variants = meta.get("variants", [])
    names = [v.get("variant") for v in variants]
    indexes = [CLASS_INDEX.get(n, -1) for n in names]
    if not names or names[0] != "no_change" or -1 in indexes or indexes != sorted(set(indexes)):
        errors.append(f"{where}: sample {key}: variants {names} are not no_change first in class-index order")
    for v in variants:
        if v.get("class_index") != CLASS_INDEX.get(v.get("variant")):
            errors.append(f"{where}: sample {key}: {v.get('variant')} has class_index {v.get('class_index')}")
        if v.get("variant") != "no_change" and (v.get("is_match") or "sidecar" not in v):
            errors.append(f"{where}: sample {key}: negative {v.get('variant')} must have is_match false and a sidecar")
    images = PNG_BEV_IMAGES if view == "bev" and ".sensor.png" in members else IMAGES[view]
    expected = {".json"} | images | {f".map.{n}.png" for n in names}
    if set(members) != expected:
        errors.append(f"{where}: {view} sample {key} has members {sorted(members)}, expected {sorted(expected)}")
    for suffix, data in members.items():
        if suffix.endswith(".png") and not data.startswith(b"\x89PNG"):
            errors.append(f"{where}: sample {key}: {suffix} is not a PNG")
        if suffix.endswith(".jpg") and not data.startswith(b"\xff\xd8"):
            errors.append(f"{where}: sample {key}: {suffix} is not a JPEG")
    t = totals.setdefault(view, {"samples": 0, "examples": 0, "examples_per_variant": {}})
    t["samples"] += 1
    t["examples"] += len(names)
    for n in names:
        t["examples_per_variant"][n] = t["examples_per_variant"].get(n, 0) + 1


def check_shard(path, shard, errors, totals):
    """Checks one shard; returns its sample count."""
    samples, order = {}, []
    with tarfile.open(path) as tar:
        for member in tar.getmembers():
            if not member.isfile():
                errors.append(f"{path}: {member.name} is not a regular file")
                continue
            if member.uid != 0 or member.gid != 0 or member.uname or member.gname:
                errors.append(f"{path}: {member.name} has owner information")
            key, suffix = split_member(member.name)
            if not order or key != order[-1]:
                if key in samples:
                    errors.append(f"{path}: members of {key} are not consecutive")
                elif order and key < order[-1]:
                    errors.append(f"{path}: sample {key} is out of order")
                samples.setdefault(key, {})
                order.append(key)
            samples[key][suffix] = tar.extractfile(member).read()
            view = VIEW_OF_SUFFIX.get("__" + key.rpartition("__")[2])
            totals.setdefault("_bytes", {}).setdefault(view, 0)
            totals["_bytes"][view] += 512 + (member.size + 511) // 512 * 512
    for key in samples:
        check_sample(path, key, samples[key], shard["log_id"], errors, totals)
    return len(samples)


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip())
        return 2
    out = argv[1]
    quiet = "--quiet" in argv
    manifest = json.load(open(os.path.join(out, "manifest.json")))
    errors = []
    if manifest.get("format") != "tbvgen.corpus_manifest/3":
        errors.append(f"manifest format {manifest.get('format')}, expected tbvgen.corpus_manifest/3")
    shard_dir = os.path.join(out, manifest["shard_dir"])
    listed = {s["name"] for s in manifest["shards"]}
    for name in sorted(os.listdir(shard_dir)):
        if name.endswith(".tar") and name not in listed and "--allow-unlisted" not in argv:
            errors.append(f"{shard_dir}/{name} is not in the manifest")
    ok_logs = {l["log_id"] for l in manifest["logs"] if l["status"] == "ok"}
    total = 0
    totals = {}  # view -> samples, examples, examples_per_variant seen in the shards
    for shard in manifest["shards"]:
        path = os.path.join(shard_dir, shard["name"])
        if shard.get("log_id") not in ok_logs or not shard["name"].startswith(shard["log_id"] + "-"):
            errors.append(f"{path}: not a shard of an ok log ({shard.get('log_id')})")
        if not os.path.exists(path):
            errors.append(f"{path} is missing")
            continue
        if os.path.getsize(path) != shard["bytes"]:
            errors.append(f"{path}: {os.path.getsize(path)} bytes, manifest says {shard['bytes']}")
        if sha256_of(path) != shard["sha256"]:
            errors.append(f"{path}: sha256 differs from the manifest")
        n = check_shard(path, shard, errors, totals)
        if n != shard["samples"]:
            errors.append(f"{path}: {n} samples, manifest says {shard['samples']}")
        total += n
    member_bytes = totals.pop("_bytes", {})
    counts = manifest["counts"]
    if total != counts["samples"]:
        errors.append(f"{total} samples in the shards, manifest counts {counts['samples']}")
    examples = sum(t["examples"] for t in totals.values())
    if examples != counts["examples"]:
        errors.append(f"{examples} examples in the shards, manifest counts {counts['examples']}")
    for view, c in counts["views"].items():
        seen = totals.get(view, {"samples": 0, "examples": 0, "examples_per_variant": {}})
        for what in ("samples", "examples", "examples_per_variant"):
            if seen[what] != c[what]:
                errors.append(f"{view} {what} in the shards: {seen[what]}, manifest counts {c[what]}")
    for e in errors:
        print("ERROR:", e)
    if not quiet:
        per_view = ", ".join(f"{v} {t['samples']} samples / {t['examples']} examples" for v, t in sorted(totals.items()))
        print(f"{len(manifest['shards'])} shard(s), {total} samples ({per_view}), {len(errors)} error(s)")
    if "--bytes" in argv:
        shard_bytes = sum(s["bytes"] for s in manifest["shards"])
        frames = counts["frames"]
        print(f"shard bytes: {shard_bytes} over {frames} frames = {shard_bytes / max(frames, 1) / 1e6:.3f} MB per frame")
        for view, c in sorted(counts["views"].items()):
            b = member_bytes.get(view, 0)
            print(f"  {view}: {b} bytes over {c['frames']} frames = {b / max(c['frames'], 1) / 1e6:.3f} MB per frame")
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
