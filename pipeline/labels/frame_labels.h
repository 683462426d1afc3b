#pragma once
// Labels of real val/test frames (docs/method.md §9.2-9.4), under two rules at once:
//  * reference: an event is in range when its Euclidean distance (crosswalk: to the boundary
//    ring; lane: to the polyline) is < radius (20 m) — what Ref's evaluation computes;
//  * paper: in range when the l-inf distance to the event geometry (crosswalk: 0 inside) is
//    < radius — the paper's "20 m in l-inf".
// With ego-view visibility (§9.3) an event counts only if it is in range AND visible.
// The frame is changed (is_match = false) when any event counts; its class is the map-side
// class of the FIRST counting event in annotation order; otherwise no_change (is_match = true).
// JSON schema: docs/stages/labels.md.
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "labels/annotations.h"
#include "labels/distances.h"
#include "labels/visibility.h"

namespace tbv {

class Config;

inline constexpr double kLabelRadiusM = 20.0;

enum class LabelRule { reference, paper };
std::string_view label_rule_name(LabelRule rule);
/// The config's labels.rule (paper or reference, default paper); tbv::Error naming the config.
LabelRule label_rule_of(const Config& config);

struct EventLabel {
  std::size_t event_index = 0;  // index into the log's events
  EventDistances distances;
  bool in_range_reference = false;  // distances.euclidean_m < radius
  bool in_range_paper = false;      // distances.linf_m < radius
  std::optional<bool> visible;      // set only when visibility was evaluated
  /// in range under the rule and (when evaluated) visible.
  bool counts(LabelRule rule) const;
};

struct RuleLabel {
  bool is_match = true;
  MapChangeClass map_class = ChangeType::NoChange;
  std::optional<std::size_t> first_event;  // the event that gave the class
  /// World-side category of the counting events of this frame (no_change when none).
  ChangeCategory category = ChangeCategory::no_change;
};

struct FrameLabel {
  std::string log_id;
  std::int64_t timestamp_ns = 0;
  Eigen::Vector2d ego_xy = Eigen::Vector2d::Zero();
  bool visibility_evaluated = false;
  std::vector<EventLabel> events;  // one per event of the log, annotation order
  RuleLabel reference;
  RuleLabel paper;
  ChangeCategory log_category = ChangeCategory::no_change;  // from all the log's events

  const RuleLabel& rule(LabelRule r) const { return r == LabelRule::reference ? reference : paper; }
};

struct LabelOptions {
  double radius_m = kLabelRadiusM;
};

/// Proximity labels (BEV, and ego-view without visibility) for a frame at `ego_xy`.
/// `log` may be nullptr: a log without a record has no events and is labelled no_change.
FrameLabel label_frame(const AnnotatedLog* log, std::string_view log_id, std::int64_t timestamp_ns,
                       const Eigen::Vector2d& ego_xy, const LabelOptions& options = {});

/// Ego-view labels with visibility: proximity at the pose's xy, then each event's visibility in
/// `camera` (the front-centre camera) is evaluated and required.
FrameLabel label_frame_ego_view(const AnnotatedLog* log, std::string_view log_id, std::int64_t timestamp_ns,
                                const SE3& city_SE3_ego, const PinholeCamera& camera,
                                const LabelOptions& options = {}, const VisibilityOptions& visibility = {});

/// One frame as JSON / a list of frames as a JSON array (input order kept). Deterministic:
/// keys sorted, numbers printed shortest-round-trip, non-finite distances as null.
nlohmann::json frame_labels_to_json(const FrameLabel& frame, const AnnotatedLog* log);
nlohmann::json frame_labels_to_json(const std::vector<FrameLabel>& frames, const AnnotationSet& set);
/// Writes frame_labels_to_json(frames, set).dump(2) + "\n" atomically.
void write_frame_labels(const std::filesystem::path& path, const std::vector<FrameLabel>& frames,
                        const AnnotationSet& set);

}  // namespace tbv
