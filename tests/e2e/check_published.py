#!/usr/bin/env python3
"""Checks that nothing half-written is published under a corpus output folder OUT, at any moment
(the kill-anywhere test runs it after every kill -9):

    tests/e2e/check_published.py OUT

- every stage folder OUT/<log_id>/<stage>/ has a record.json that parses, and holds exactly the
  files its record lists as outputs, each with the listed size and sha256 (a folder is swapped
  into place whole, its record last);
- every stamp OUT/<log_id>/.tbv/<stage>.stamp is a whole key (its "stage" and "config" lines);
- every shard OUT/shards/<name>.tar reads to its end with tarfile (temporary files, whose names
  start with a dot, are skipped);
- OUT/manifest.json, when there is one, verifies (scripts/verify_corpus.py --allow-unlisted).
Staging and swap folders (names starting with a dot: .<stage>.staging-*, .<stage>.old-*) and
the .tbv lock folders are not published and not checked. Exit 0 when all checks pass.
"""
import hashlib
import json
import os
import subprocess
import sys
import tarfile


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_stage_dir(stage_dir, errors):
    record_path = os.path.join(stage_dir, "record.json")
    try:
        record = json.load(open(record_path))
    except (OSError, ValueError) as e:
        errors.append(f"{record_path}: {e}")
        return
    listed = {o["path"]: o for o in record.get("outputs", [])}
    present = set()
    for root, _, files in os.walk(stage_dir):
        for name in files:
            rel = os.path.relpath(os.path.join(root, name), stage_dir)
            if rel != "record.json":
                present.add(rel)
    for rel in sorted(present - listed.keys()):
        errors.append(f"{stage_dir}/{rel}: not in the record's outputs")
    for rel, o in sorted(listed.items()):
        path = os.path.join(stage_dir, rel)
        if rel not in present:
            errors.append(f"{path}: listed in the record, missing")
        elif os.path.getsize(path) != o["bytes"] or sha256_of(path) != o["sha256"]:
            errors.append(f"{path}: not the size or sha256 its record lists")
        elif rel.endswith(".json"):
            try:
                json.load(open(path))
            except ValueError as e:
                errors.append(f"{path}: {e}")


def main(argv):
    out = argv[1]
    errors = []
    stage_dirs = 0
    for log_id in sorted(os.listdir(out)):
        log_dir = os.path.join(out, log_id)
        if log_id.startswith(".") or log_id == "shards" or not os.path.isdir(log_dir):
            continue
        for stage in sorted(os.listdir(log_dir)):
            path = os.path.join(log_dir, stage)
            if stage.startswith(".") or not os.path.isdir(path):
                continue
            stage_dirs += 1
            check_stage_dir(path, errors)
        tbv = os.path.join(log_dir, ".tbv")
        for name in sorted(os.listdir(tbv)) if os.path.isdir(tbv) else []:
            if name.endswith(".stamp"):
                lines = open(os.path.join(tbv, name)).read().splitlines()
                if not lines or lines[0] != "stage " + name[: -len(".stamp")] or not any(
                        l.startswith("config ") for l in lines):
                    errors.append(f"{tbv}/{name}: not a whole stamp")
    shard_dir = os.path.join(out, "shards")
    tars = sorted(n for n in os.listdir(shard_dir) if n.endswith(".tar") and not n.startswith(".")) \
        if os.path.isdir(shard_dir) else []
    for name in tars:
        try:
            with tarfile.open(os.path.join(shard_dir, name)) as tar:
                for member in tar:
                    tar.extractfile(member).read()
        except (OSError, tarfile.TarError) as e:
            errors.append(f"{shard_dir}/{name}: {e}")
    manifest = os.path.exists(os.path.join(out, "manifest.json"))
    if manifest:
        verify = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "verify_corpus.py")
        run = subprocess.run([sys.executable, verify, out, "--quiet", "--allow-unlisted"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            errors.append(f"{out}/manifest.json does not verify: {run.stdout.strip()} {run.stderr.strip()}")
    for e in errors:
        print("ERROR:", e)
    print(f"{stage_dirs} stage folder(s), {len(tars)} shard(s), manifest {'present' if manifest else 'absent'}: "
          f"{len(errors)} error(s)")
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
