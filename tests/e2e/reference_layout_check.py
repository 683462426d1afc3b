#!/usr/bin/env python3
"""Checks a tbv-export folder the way the TbV reference's loaders read it, against the corpus it
came from. Written independently of the exporter from the layout description in
docs/stages/export.md: the same globs, the same name parsing, the same size rule.

    reference_layout_check.py EXPORT_DIR CORPUS_OUT [--expect-bev-size 2001x2001]

Checks, printing one PASS/FAIL line each, exit status 1 on any failure:
  * rendered/ (and rendered_egoview/) hold exactly one folder (the loaders take the first of R/*);
  * every sensor orthoimage the glob finds parses to (log id, timestamp) by the reference's rule
    (log id = everything before "_315") and is a frame of an ok log of the corpus; every frame of
    the corpus is found;
  * every variant's map beside a frame is a JPEG of the sensor image's size, and the set of
    (log, frame, variant) examples equals what the corpus holds (variants whose sidecar says ok;
    val/test logs no_change only);
  * is_match = (variant == no_change) equals the corpus's label of each training example; for
    annotated frames the corpus's real-change label is reported;
  * the map pixels are the corpus's map in RGB order (a channel swap would show);
  * ego-view maps are named by the camera timestamp, have the camera image's size, and that image
    is at tbv_dataroot/<log>/sensors/cameras/ring_front_center/<camera_ts>.jpg.
Only the standard library: JPEG and PNG headers are read here (sizes, component count); the
pixel comparison runs when PIL and numpy are installed and is reported as skipped otherwise.
"""
import argparse
import glob
import json
import os
import struct
import sys

try:
    import numpy as np
    from PIL import Image
except ImportError:  # header checks only
    np = Image = None


def _corpus_module():
    """python/tbvgen/corpus.py (standard library only), loaded from its file: the package's
    __init__ imports torch, which this script does not need."""
    import importlib.util
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python", "tbvgen", "corpus.py")
    spec = importlib.util.spec_from_file_location("tbvgen_corpus", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


VARIANTS = list(_corpus_module().VARIANTS)

failures = 0


def check(what, ok, detail=""):
    global failures
    print(("PASS: " if ok else "FAIL: ") + what + ("" if ok or not detail else f" ({detail})"))
    if not ok:
        failures += 1


def load(path):
    with open(path) as f:
        return json.load(f)


def jpeg_info(path):
    """(width, height, components) from a baseline or progressive JPEG's SOF marker, else None."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        length = struct.unpack(">H", data[i + 2:i + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            height, width = struct.unpack(">HH", data[i + 5:i + 9])
            return width, height, data[i + 9]
        i += 2 + length
    return None


def image_size(path):
    """(width, height) of a JPEG or PNG."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] == b"\x89PNG\r\n\x1a\n":
        return struct.unpack(">II", head[16:24])
    info = jpeg_info(path)
    return info[:2] if info else None


def parse_bev_sensor(name):
    """<log_id>_<ts>_rgb_interpTruelinear_projmethodray_tracing.jpg -> (log_id, ts)."""
    stem = os.path.basename(name)
    log_id = stem.split("_315")[0]
    rest = stem[len(log_id) + 1:]
    return log_id, rest.split("_")[0]


def parse_ego_map(name):
    """<log_id>_ring_front_center_<camera_ts>_vectormap.jpg -> (log_id, camera_ts)."""
    stem = os.path.basename(name)
    before = stem.split("_315")[0]
    log_id = before[: -len("_ring_front_center")] if before.endswith("_ring_front_center") else None
    rest = stem[len(before) + 1:]
    return log_id, rest.split("_")[0]


def corpus_examples(corpus, view):
    """(log, ts, variant) -> corpus is_match, from the per-log stage folders; plus per log split."""
    manifest = load(os.path.join(corpus, "manifest.json"))
    examples, splits, real = {}, {}, {}
    for entry in manifest["logs"]:
        if entry["status"] != "ok":
            continue
        log = entry["log_id"]
        splits[log] = entry["split"]
        eval_split = entry["split"] in ("val", "test")
        out = os.path.join(corpus, log)
        if view == "bev":
            labels_path = os.path.join(out, "rasterize", "labels.json")
            frames = [str(f["timestamp_ns"]) for f in load(os.path.join(out, "ingest", "log.json"))["frames"]]
            names = {ts: ts for ts in frames}
            status_of = lambda sidecar: sidecar.get("status")
            stage = "perturb"
        else:
            labels_path = os.path.join(out, "egoview", "labels.json")
            ego = load(os.path.join(out, "egoview", "frames.json"))["frames"]
            names = {str(f["timestamp_ns"]): str(f["camera_timestamp_ns"]) for f in ego if f.get("status") == "ok"}
            status_of = lambda sidecar: sidecar.get("egoview", {}).get("status")
            stage = "egoview"
        labels = {}
        if os.path.exists(labels_path):
            doc = load(labels_path)
            for f in (doc["frames"] if isinstance(doc, dict) else doc):
                labels[str(f["timestamp_ns"])] = f
        for ts, name in names.items():
            is_match = labels[ts]["is_match"] if ts in labels and "is_match" in labels[ts] else True
            if ts in labels:
                real[(log, name)] = labels[ts]
            examples[(log, name, "no_change")] = is_match
            if eval_split:
                continue
            for variant in VARIANTS[1:]:
                sidecar = os.path.join(out, stage, f"{ts}.{variant}.json")
                if os.path.exists(sidecar) and status_of(load(sidecar)) == "ok":
                    examples[(log, name, variant)] = False
    return manifest, examples, splits, real


def only_folder(root, what):
    entries = sorted(glob.glob(os.path.join(root, "*")))
    check(f"{what}: exactly one folder under {os.path.basename(root)}/", len(entries) == 1 and os.path.isdir(entries[0]),
          f"found {[os.path.basename(e) for e in entries]}")
    return entries[0] if entries else root


def same_pixels(jpeg_path, png_path):
    a = np.asarray(Image.open(jpeg_path).convert("RGB"), dtype=np.int16)
    b = np.asarray(Image.open(png_path).convert("RGB"), dtype=np.int16)
    if a.shape != b.shape:
        return False, f"shape {a.shape} vs {b.shape}"
    err = float(np.abs(a - b).mean())
    swapped = float(np.abs(a - b[..., ::-1]).mean())
    return err < 2.0 and (err < swapped or swapped < 2.0), f"mean abs error {err:.2f} (channel-swapped: {swapped:.2f})"


def check_bev(export, corpus, expect_size):
    d = only_folder(os.path.join(export, "rendered"), "BEV")
    manifest, expected, splits, real = corpus_examples(corpus, "bev")
    sensors = sorted(glob.glob(os.path.join(d, "*_rgb_interpTruelinear*ray_tracing*.jpg")))
    found, sizes_ok, bad_sizes = {}, True, []
    frames = set()
    for path in sensors:
        log, ts = parse_bev_sensor(path)
        frames.add((log, ts))
        info = jpeg_info(path)
        size = info[:2] if info else None
        if info is None or info[2] != 3 or (expect_size and size != expect_size):
            bad_sizes.append(f"{os.path.basename(path)}: JPEG (width, height, components) {info}")
        for variant in VARIANTS:
            map_path = os.path.join(d, variant, f"{log}_{ts}_vectormap.jpg")
            if not os.path.exists(map_path):
                continue
            found[(log, ts, variant)] = variant == "no_change"  # the reference's label
            m = jpeg_info(map_path)
            if m is None or m[:2] != size or m[2] != 3:
                sizes_ok = False
                bad_sizes.append(f"{variant}/{os.path.basename(map_path)}: {m} vs {size}")
    corpus_frames = {(log, ts) for (log, ts, _v) in expected}
    check(f"BEV: the glob finds every corpus frame ({len(corpus_frames)}) and nothing else ({len(frames)})",
          frames == corpus_frames, f"missing {sorted(corpus_frames - frames)[:3]}, extra {sorted(frames - corpus_frames)[:3]}")
    check("BEV: every sensor image is an RGB JPEG of the expected size and every map has its size",
          sizes_ok and not bad_sizes, "; ".join(bad_sizes[:3]))
    check(f"BEV: every (frame, variant) example of the corpus has its map, and no other ({len(expected)})",
          set(found) == set(expected),
          f"missing {sorted(set(expected) - set(found))[:3]}, extra {sorted(set(found) - set(expected))[:3]}")
    train = [k for k in found if splits.get(k[0]) not in ("val", "test")]
    check(f"BEV: is_match (variant == no_change) equals the corpus's label for all {len(train)} training examples",
          all(found[k] == expected.get(k) for k in train))
    per_variant = {}
    for (_l, _t, v) in found:
        per_variant[v] = per_variant.get(v, 0) + 1
    print("  BEV examples per variant: " + ", ".join(f"{v} {per_variant.get(v, 0)}" for v in VARIANTS))
    for (log, ts), label in sorted(real.items()):
        print(f"  annotated frame {log} {ts}: corpus is_match {label.get('is_match')} (the reference recomputes it)")
    # Pixels: one example of each variant against the corpus's PNG.
    if np is None:
        print("SKIP: BEV map pixels against the corpus's PNGs (PIL and numpy are not installed)")
        return manifest, per_variant
    checked = {}
    for (log, ts, variant) in sorted(found):
        if variant in checked:
            continue
        png = os.path.join(corpus, log, "rasterize" if variant == "no_change" else "perturb",
                           f"{ts}.map.png" if variant == "no_change" else f"{ts}.{variant}.map.png")
        checked[variant] = same_pixels(os.path.join(d, variant, f"{log}_{ts}_vectormap.jpg"), png)
    check(f"BEV: map pixels are the corpus's maps in RGB order ({len(checked)} variants)",
          bool(checked) and all(ok for ok, _ in checked.values()),
          "; ".join(f"{v}: {why}" for v, (ok, why) in checked.items() if not ok))
    return manifest, per_variant


def check_egoview(export, corpus):
    d = only_folder(os.path.join(export, "rendered_egoview"), "ego-view")
    _m, expected, splits, _real = corpus_examples(corpus, "egoview")
    found, problems = {}, []
    for variant in VARIANTS:
        for path in sorted(glob.glob(os.path.join(d, variant, "*_vectormap.jpg"))):
            log, camera_ts = parse_ego_map(path)
            if log is None:
                problems.append(f"cannot parse {os.path.basename(path)}")
                continue
            found[(log, camera_ts, variant)] = variant == "no_change"
            image = os.path.join(export, "tbv_dataroot", log, "sensors", "cameras", "ring_front_center",
                                 f"{camera_ts}.jpg")
            if not os.path.exists(image):
                problems.append(f"no camera image {image}")
                continue
            m, im = jpeg_info(path), image_size(image)
            if m is None or m[:2] != im or m[2] != 3:
                problems.append(f"{os.path.basename(path)}: {m} vs camera {im}")
    check(f"ego-view: every map parses, has its camera image at tbv_dataroot, and the image's size ({len(found)})",
          not problems, "; ".join(problems[:3]))
    check(f"ego-view: the (frame, variant) examples equal the corpus's ({len(expected)})", set(found) == set(expected),
          f"missing {sorted(set(expected) - set(found))[:3]}, extra {sorted(set(found) - set(expected))[:3]}")
    train = [k for k in found if splits.get(k[0]) not in ("val", "test")]
    check(f"ego-view: is_match equals the corpus's label for all {len(train)} training examples",
          all(found[k] == expected.get(k) for k in train))
    per_variant = {}
    for (_l, _t, v) in found:
        per_variant[v] = per_variant.get(v, 0) + 1
    return per_variant


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("export")
    parser.add_argument("corpus")
    parser.add_argument("--expect-bev-size", default="2001x2001")
    args = parser.parse_args()
    w, h = (int(v) for v in args.expect_bev_size.split("x"))
    manifest = load(os.path.join(args.corpus, "manifest.json"))
    view = manifest.get("viewpoint", "both")
    counts = manifest.get("counts", {}).get("views", {})
    if view in ("bev", "both"):
        _m, per_variant = check_bev(args.export, args.corpus, (w, h))
        if "bev" in counts and "samples_per_variant" in counts["bev"]:
            check("BEV: maps per variant equal the manifest's BEV samples per variant",
                  {k: v for k, v in per_variant.items()} == counts["bev"]["samples_per_variant"],
                  f"{per_variant} vs {counts['bev']['samples_per_variant']}")
    if view in ("egoview", "both"):
        per_variant = check_egoview(args.export, args.corpus)
        if "egoview" in counts and "samples_per_variant" in counts["egoview"]:
            check("ego-view: maps per variant equal the manifest's ego-view samples per variant",
                  per_variant == counts["egoview"]["samples_per_variant"],
                  f"{per_variant} vs {counts['egoview']['samples_per_variant']}")
    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
