#pragma once
// Which LiDAR sweeps become frames, and which are ray-cast during warm-up.
//
// Frames (docs/method.md §3.1, `generate_eval_timestamp_list.py`): visit the sweeps in time
// order, skip unusable ones (a required camera without an image, or no pose), keep the first
// usable sweep, then keep a sweep when its 2-D ego position is STRICTLY more than
// frame_spacing_m (Euclidean, xy) from the last kept sweep.
//
// Casts (docs/method.md §4.8, the BEV temporal loop): starting from last_cast_xy = (0, 0) and
// no casts, a sweep is cast when it is usable and either it is a frame, or fewer than
// warmup_casts casts have been done and it moved strictly more than warmup_min_motion_m from
// the last cast. Every frame is a cast; "warm-up casts" are the casts that are not frames.
// The ortho stage replays this schedule instead of re-deriving it.
//
// Official frames (ingest.frames: official, log/official_frames.h): the frames are given as
// timestamps instead; each must be a sweep of the log with a pose, and such a sweep counts as
// usable for the cast schedule whatever its cameras (the reference renders every official frame).
#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tbv {

struct SweepCandidate {
  std::int64_t timestamp_ns = 0;
  bool usable = false;                           // pose known and every required camera matched
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // ego position in the city frame at timestamp_ns
};

struct FrameSelectionOptions {
  double frame_spacing_m = 5.0;
  int warmup_casts = 10;
  double warmup_min_motion_m = 0.5;
};

struct SweepSchedule {
  std::vector<bool> is_frame;                     // one entry per candidate
  std::vector<bool> is_cast;                      // frames included
  std::vector<std::size_t> frames() const;        // indices of the frames, in time order
  std::vector<std::size_t> warmup_casts() const;  // indices of casts that are not frames
};

/// Candidates must be in strictly increasing timestamp order (std::logic_error otherwise).
std::vector<bool> select_frames(std::span<const SweepCandidate> sweeps, double frame_spacing_m);
std::vector<bool> select_casts(std::span<const SweepCandidate> sweeps, const std::vector<bool>& is_frame,
                               int warmup_casts, double warmup_min_motion_m);
SweepSchedule schedule_sweeps(std::span<const SweepCandidate> sweeps, const FrameSelectionOptions& options);

/// Frame flags for exactly `timestamps` (ascending): tbv::Error(where, ...) naming the first
/// timestamp with no sweep in `sweeps`, or whose sweep has no pose (`has_pose[i]`).
std::vector<bool> frames_at_timestamps(std::span<const SweepCandidate> sweeps,
                                       const std::vector<bool>& has_pose,
                                       std::span<const std::int64_t> timestamps, const std::string& where);
/// The schedule with the frames given (official frames): those sweeps are made usable, then the
/// casts are selected as usual.
SweepSchedule schedule_sweeps_with_frames(std::vector<SweepCandidate> sweeps, std::vector<bool> is_frame,
                                          const FrameSelectionOptions& options);

}  // namespace tbv
