#include "labels/frame_labels.h"

#include <fmt/format.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"

namespace tbv {

namespace {

using nlohmann::json;

// The first counting event gives the class; the category comes from all counting events.
RuleLabel rule_label(const AnnotatedLog* log, const std::vector<EventLabel>& events, LabelRule rule) {
  RuleLabel label;
  bool deletion = false, addition = false, lane = false;
  for (const EventLabel& e : events) {
    if (!e.counts(rule)) continue;
    const ChangeEvent& event = log->events[e.event_index];
    if (!label.first_event) {
      label.first_event = e.event_index;
      label.map_class = event.map_class;
      label.is_match = false;
    }
    deletion |= event.map_class == ChangeType::DeleteCrosswalk;  // map side, as log_category
    addition |= event.map_class == ChangeType::InsertCrosswalk;
    lane |= event.world_type == WorldChangeType::lane_geometry_change;
  }
  label.category = category_from_flags(deletion, addition, lane);
  return label;
}

void finish_frame(FrameLabel& frame, const AnnotatedLog* log) {
  frame.reference = rule_label(log, frame.events, LabelRule::reference);
  frame.paper = rule_label(log, frame.events, LabelRule::paper);
  frame.log_category = log != nullptr ? log_category(*log) : ChangeCategory::no_change;
}

// Non-finite distances (events without geometry) become null: JSON has no infinity.
json distance_json(double d) {
  return std::isfinite(d) ? json(d) : json(nullptr);
}

json optional_text_json(const std::optional<std::string>& text) {
  return text ? json(*text) : json(nullptr);
}

json event_json(const EventLabel& e, const ChangeEvent& event) {
  json out = {
      {"event_index", e.event_index},
      {"world_change_type", world_change_type_name(event.world_type)},
      {"map_class_index", class_index(event.map_class)},
      {"map_class_name", map_change_class_name(event.map_class)},
      {"has_geometry", event.has_geometry},
      {"distance_m", distance_json(e.distances.euclidean_m)},
      {"polygon_distance_m", distance_json(e.distances.euclidean_region_m)},
      {"linf_distance_m", distance_json(e.distances.linf_m)},
      {"in_range_reference", e.in_range_reference},
      {"in_range_paper", e.in_range_paper},
      {"visible", e.visible ? json(*e.visible) : json(nullptr)},
  };
  if (!event.is_crosswalk()) {
    out["previous_type"] = optional_text_json(event.previous_type);
    out["new_type"] = optional_text_json(event.new_type);
  }
  return out;
}

void add_rule_json(json& out, const RuleLabel& label, LabelRule rule) {
  const std::string suffix = fmt::format("_{}", label_rule_name(rule));
  out["is_match" + suffix] = label.is_match;
  out["class_index" + suffix] = class_index(label.map_class);
  out["class_name" + suffix] = map_change_class_name(label.map_class);
  out["first_event" + suffix] = label.first_event ? json(*label.first_event) : json(nullptr);
  out["category" + suffix] = change_category_name(label.category);
}

}  // namespace

std::string_view label_rule_name(LabelRule rule) {
  return rule == LabelRule::reference ? "reference" : "paper";
}

LabelRule label_rule_of(const Config& config) {
  const std::string rule = config.option<std::string>("labels.rule");
  if (rule == "paper") return LabelRule::paper;
  if (rule == "reference") return LabelRule::reference;
  fail(config.origin(), "key 'labels.rule' must be paper or reference (got '{}')", rule);
}

bool EventLabel::counts(LabelRule rule) const {
  const bool in_range = rule == LabelRule::reference ? in_range_reference : in_range_paper;
  return in_range && visible.value_or(true);
}

FrameLabel label_frame(const AnnotatedLog* log, std::string_view log_id, std::int64_t timestamp_ns,
                       const Eigen::Vector2d& ego_xy, const LabelOptions& options) {
  FrameLabel frame;
  frame.log_id = std::string(log_id);
  frame.timestamp_ns = timestamp_ns;
  frame.ego_xy = ego_xy;
  if (log != nullptr) {
    for (const ChangeEvent& event : log->events) {
      EventLabel e;
      e.event_index = event.index_in_log;
      e.distances = event_distances(event, ego_xy);
      e.in_range_reference = e.distances.euclidean_m < options.radius_m;
      e.in_range_paper = e.distances.linf_m < options.radius_m;
      frame.events.push_back(e);
    }
  }
  finish_frame(frame, log);
  return frame;
}

FrameLabel label_frame_ego_view(const AnnotatedLog* log, std::string_view log_id, std::int64_t timestamp_ns,
                                const SE3& city_SE3_ego, const PinholeCamera& camera,
                                const LabelOptions& options, const VisibilityOptions& visibility) {
  FrameLabel frame = label_frame(log, log_id, timestamp_ns, city_SE3_ego.translation().head<2>(), options);
  frame.visibility_evaluated = true;
  for (EventLabel& e : frame.events)
    e.visible = event_visible(log->events[e.event_index], city_SE3_ego, camera, visibility);
  finish_frame(frame, log);
  return frame;
}

json frame_labels_to_json(const FrameLabel& frame, const AnnotatedLog* log) {
  json out = {
      {"log_id", frame.log_id},
      {"timestamp_ns", frame.timestamp_ns},
      {"ego_xy", {frame.ego_xy.x(), frame.ego_xy.y()}},
      {"visibility_evaluated", frame.visibility_evaluated},
      {"log_category", change_category_name(frame.log_category)},
  };
  add_rule_json(out, frame.reference, LabelRule::reference);
  add_rule_json(out, frame.paper, LabelRule::paper);
  json events = json::array();
  for (const EventLabel& e : frame.events) {
    TBV_CHECK(log != nullptr && e.event_index < log->events.size(), frame.log_id,
              "frame {}: event {} is not in the given annotations", frame.timestamp_ns, e.event_index);
    events.push_back(event_json(e, log->events[e.event_index]));
  }
  out["events"] = std::move(events);
  return out;
}

json frame_labels_to_json(const std::vector<FrameLabel>& frames, const AnnotationSet& set) {
  json out = json::array();
  for (const FrameLabel& frame : frames) out.push_back(frame_labels_to_json(frame, set.find(frame.log_id)));
  return out;
}

void write_frame_labels(const std::filesystem::path& path, const std::vector<FrameLabel>& frames,
                        const AnnotationSet& set) {
  write_file_atomic(path, frame_labels_to_json(frames, set).dump(2) + "\n");
}

}  // namespace tbv
