#!/usr/bin/env python3
"""The table of `make bench-corpus` (scripts/bench-corpus.sh collects the figures).

Per log and stage: CPU seconds per frame (user + sys), wall seconds per frame, peak RSS (medians
over the runs), the stage's floor in the same run and the ratio to it; BEV all-in; the whole
`make corpus` with -j2 and 2 threads; shard bytes per frame; the projection to the TbV corpus;
and, from a procedural log twice as long, whether the cost per frame and the peak RSS stay flat.
"""
import argparse
import json
import statistics
import tarfile
from pathlib import Path

TBV_FRAMES = 54_214  # the full TbV corpus
BEV_STAGES = ["ingest", "groundmesh", "ortho", "rasterize", "perturb", "shard"]


def medians(path):
    """(cpu_s, wall_s, rss_mb) medians of the runs recorded in `path`."""
    runs = [tuple(float(v) for v in line.split()) for line in path.read_text().splitlines() if line.strip()]
    cpu, wall, rss = (statistics.median(column) for column in zip(*runs))
    return cpu, wall, rss / 1024.0


def frames_of(corpus, log_id):
    return len(json.loads((corpus / log_id / "ingest" / "log.json").read_text())["frames"])


def shard_bytes(corpus):
    """{log_id: {"bev": bytes, "egoview": bytes}} of every shard member (tar header and padding included)."""
    out = {}
    for tar in sorted((corpus / "shards").glob("*.tar")):
        with tarfile.open(tar) as archive:
            for member in archive.getmembers():
                if not member.isfile():
                    continue
                log_id = member.name.split("/", 1)[0]
                view = "egoview" if "__ego" in member.name or ".ego_" in member.name else "bev"
                padded = 512 + (member.size + 511) // 512 * 512
                out.setdefault(log_id, {"bev": 0, "egoview": 0})[view] += padded
    return out


def floor_of(stage, floors):
    """The stage's floor in CPU seconds for the whole log (None when it has none)."""
    encode = floors["encode"]
    return {
        # tbv-ortho rasterises the mesh into each image; Embree's cast of the same rays is printed
        # beside it, for comparison.
        "ortho": floors["decode_cpu_s"] + floors["raster_cpu_s"] + encode["ortho_cpu_s"],
        "rasterize": encode["rasterize_cpu_s"],
        "perturb": encode["perturb_cpu_s"],
        "egoview": encode["egoview_cpu_s"],
    }.get(stage)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    for name in ("--logs", "--times", "--floors", "--corpus", "--json"):
        parser.add_argument(name, required=True)
    parser.add_argument("--stages", required=True, help="space-separated stage names, in run order")
    parser.add_argument("--double", nargs=3, metavar=("NAME", "LOG_ID", "OUT"),
                        help="the 2x log: its name in the times folder, its id and its output folder")
    args = parser.parse_args()
    times, corpus = Path(args.times), Path(args.corpus)
    stages = args.stages.split()
    logs = [line.split() for line in Path(args.logs, "ids.txt").read_text().splitlines() if line.strip()]
    floors = {f["log_id"]: f for f in map(json.loads, Path(args.floors).read_text().splitlines())}
    shards = shard_bytes(corpus)

    results = {"logs": [], "corpus": {}}
    header = f"{'stage':<12} {'CPU-s/frame':>11} {'wall-s/frame':>12} {'peak RSS MB':>11} {'floor CPU-s':>11} {'x floor':>8}"
    for name, log_id in logs:
        frames = frames_of(corpus, log_id)
        floor = floors[log_id]
        print(f"\n{name} ({log_id}): {frames} frames, {floor['images']} cast images, {floor['rays'] / 1e6:.1f} M rays")
        print(header)
        row = {"name": name, "log_id": log_id, "frames": frames, "stages": {}, "floors": floor}
        for stage in stages:
            cpu, wall, rss = medians(times / f"{name}.{stage}")
            f = floor_of(stage, floor)
            per = {"cpu_s_per_frame": cpu / frames, "wall_s_per_frame": wall / frames, "peak_rss_mb": rss}
            if f is not None:
                per["floor_cpu_s_per_frame"] = f / frames
                per["x_floor"] = cpu / f if f > 0 else None
            row["stages"][stage] = per
            floor_text = f"{f / frames:11.3f} {cpu / f:8.1f}" if f else f"{'-':>11} {'-':>8}"
            print(f"{stage:<12} {cpu / frames:11.3f} {wall / frames:12.3f} {rss:11.0f} {floor_text}")
        bev = sum(row["stages"][s]["cpu_s_per_frame"] for s in BEV_STAGES if s in row["stages"])
        bytes_ = shards.get(log_id, {"bev": 0, "egoview": 0})
        row["bev_all_in_cpu_s_per_frame"] = bev
        row["shard_mb_per_frame"] = {view: b / frames / 1e6 for view, b in bytes_.items()}
        print(f"BEV all-in {bev:.3f} CPU-s/frame; shard bytes per frame: BEV {bytes_['bev'] / frames / 1e6:.2f} MB,"
              f" ego-view {bytes_['egoview'] / frames / 1e6:.2f} MB")
        print(f"floors per frame: decode {floor['decode_cpu_s'] / frames:.3f}, mesh rasterisation "
              f"{floor['raster_cpu_s'] / frames:.3f} (Embree packets of the same rays: "
              f"{floor['cast_cpu_s'] / frames:.3f}) CPU-s; encode ortho {floor['encode']['ortho_cpu_s'] / frames:.3f}, "
              f"rasterize {floor['encode']['rasterize_cpu_s'] / frames:.3f}, perturb "
              f"{floor['encode']['perturb_cpu_s'] / frames:.3f}, egoview {floor['encode']['egoview_cpu_s'] / frames:.3f}")
        results["logs"].append(row)

    total_frames = sum(r["frames"] for r in results["logs"])
    cpu, wall, rss = medians(times / "corpus")
    one_thread_wall = sum(medians(times / f"{name}.{s}")[1] for name, _ in logs for s in stages)
    cpu1, wall1, _ = medians(times / "corpus-1thread")
    results["corpus"] = {"frames": total_frames, "cpu_s_per_frame": cpu / total_frames,
                         "wall_s_per_frame": wall / total_frames, "peak_rss_mb": rss,
                         "one_thread_wall_s_per_frame": wall1 / total_frames,
                         "wall_vs_one_thread_corpus": wall / wall1,
                         "wall_vs_one_thread": wall / one_thread_wall}
    print(f"\nmake corpus -j2, 2 threads per stage, {total_frames} frames: {cpu / total_frames:.3f} CPU-s/frame, "
          f"{wall / total_frames:.3f} wall-s/frame, peak RSS {rss:.0f} MB; "
          f"{wall / wall1:.2f} x the same make corpus on one thread (-j1, {wall1 / total_frames:.3f} wall-s/frame, "
          f"{cpu1 / total_frames:.3f} CPU-s/frame), {wall / one_thread_wall:.2f} x the sum of the one-thread stages' wall")

    bev = statistics.mean(r["bev_all_in_cpu_s_per_frame"] for r in results["logs"])
    ego = statistics.mean(r["stages"].get("egoview", {}).get("cpu_s_per_frame", 0.0) for r in results["logs"])
    mb = statistics.mean(r["shard_mb_per_frame"]["bev"] for r in results["logs"])
    mb_ego = statistics.mean(r["shard_mb_per_frame"]["egoview"] for r in results["logs"])
    results["projection"] = {"frames": TBV_FRAMES, "bev_hours_2_cores": TBV_FRAMES * bev / 2 / 3600,
                             "with_egoview_hours_2_cores": TBV_FRAMES * (bev + ego) / 2 / 3600,
                             "bev_shard_gb": TBV_FRAMES * mb / 1e3, "egoview_shard_gb": TBV_FRAMES * mb_ego / 1e3}
    p = results["projection"]
    print(f"TbV ({TBV_FRAMES:,} frames), from the mean of the two logs: BEV {p['bev_hours_2_cores']:.1f} h on 2 cores "
          f"({p['with_egoview_hours_2_cores']:.1f} h with the ego-view), shards {p['bev_shard_gb']:.0f} GB BEV + "
          f"{p['egoview_shard_gb']:.0f} GB ego-view")
    if args.double:
        results["linearity"] = linearity(args.double, logs[0], times, corpus, stages)
    Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


def linearity(double, single, times, corpus, stages):
    """Per stage, CPU-s per frame and peak RSS of the 2x log against the first benchmark log."""
    name2, log_id2, out2 = double
    name1, log_id1 = single
    frames1, frames2 = frames_of(corpus, log_id1), frames_of(Path(out2), log_id2)
    print(f"\nlinearity: {name1} ({frames1} frames) against {name2} ({frames2} frames), 1 thread")
    print(f"{'stage':<12} {'CPU-s/frame':>11} {'2x log':>8} {'ratio':>6} {'RSS MB':>7} {'2x log':>7}")
    rows = {}
    for stage in stages:
        cpu1, _, rss1 = medians(times / f"{name1}.{stage}")
        cpu2, _, rss2 = medians(times / f"{name2}.{stage}")
        a, b = cpu1 / frames1, cpu2 / frames2
        rows[stage] = {"cpu_s_per_frame": a, "cpu_s_per_frame_2x": b, "peak_rss_mb": rss1, "peak_rss_mb_2x": rss2}
        print(f"{stage:<12} {a:11.3f} {b:8.3f} {b / a if a else 0:6.2f} {rss1:7.0f} {rss2:7.0f}")
    bev1 = sum(rows[s]["cpu_s_per_frame"] for s in BEV_STAGES if s in rows)
    bev2 = sum(rows[s]["cpu_s_per_frame_2x"] for s in BEV_STAGES if s in rows)
    print(f"BEV all-in {bev1:.3f} -> {bev2:.3f} CPU-s/frame ({bev2 / bev1:.2f}x) with {frames2 / frames1:.1f}x the frames")
    return {"frames": frames1, "frames_2x": frames2, "stages": rows, "bev_all_in_ratio": bev2 / bev1}


if __name__ == "__main__":
    main()
