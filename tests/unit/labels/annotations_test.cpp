// The annotation reader: hand-made quirks and errors, and the counts of the real val file
// (docs/method.md §9.1, data README "tbv_annotations").
#include "labels/annotations.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>

#include "core/error.h"
#include "test_support.h"

namespace tbv {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_annotations(text, "ann.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Annotations, ParsesBothSupercategoriesAndTheQuirks) {
  const AnnotationSet set = parse_annotations(R"([
    {"_comment": "new paint", "log_id": "A", "events": [
      {"change_type": "insert_crosswalk", "supercategory": "crosswalk_change", "City Coords": [5, 5],
       "GPS Coords": [1, 2], "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]]},
      {"change_type": "lane_geometry_change", "supercategory": "lane_geometry_change",
       "previous_type": "NONE", "new_type": "", "note": "free text",
       "change_endpoints": [
         {"type": "start", "City Coords": [0, 0], "GPS Coords": [1, 2]},
         {"type": "middle", "City Coords": [1, 0], "GPS Coordinates": [1, 2]},
         {"type": "end", "City Coords": [2, 0]}]}]},
    {"comment": "no change", "log_id": "B", "events": [], "google_maps_url": "x"}
  ])",
                                              "ann.json");
  ASSERT_EQ(set.logs.size(), 2u);
  EXPECT_TRUE(set.warnings.empty());
  const AnnotatedLog& a = set.logs[0];
  EXPECT_EQ(a.comment, "new paint");
  EXPECT_EQ(set.logs[1].comment, "no change");
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0].world_type, WorldChangeType::insert_crosswalk);
  EXPECT_EQ(a.events[0].map_class, ChangeType::DeleteCrosswalk);
  EXPECT_EQ(a.events[0].polygon.size(), 4u);
  EXPECT_TRUE(a.events[0].has_geometry);
  const ChangeEvent& lane = a.events[1];
  EXPECT_EQ(lane.map_class, ChangeType::ChangeLaneMarkingColor);
  EXPECT_EQ(lane.index_in_log, 1u);
  EXPECT_EQ(lane.previous_type, std::optional<std::string>("NONE"));
  EXPECT_EQ(lane.new_type, std::nullopt);  // empty string reads as absent
  ASSERT_EQ(lane.endpoints.size(), 3u);
  EXPECT_EQ(lane.endpoints[1].type, "middle");
  EXPECT_EQ(lane.endpoints[0].gps_key, GpsKeySpelling::gps_coords);
  EXPECT_EQ(lane.endpoints[1].gps_key, GpsKeySpelling::gps_coordinates);
  EXPECT_EQ(lane.endpoints[2].gps_key, GpsKeySpelling::missing);
  EXPECT_EQ(gps_key_counts(set), (std::array<std::size_t, 3>{1, 1, 1}));
  EXPECT_EQ(set.find("B"), &set.logs[1]);
  EXPECT_EQ(set.find("C"), nullptr);
  EXPECT_EQ(set.event_count(), 2u);
}

TEST(Annotations, EventsWithoutGeometryAreKeptFlaggedAndWarned) {
  const AnnotationSet set = parse_annotations(R"([{"log_id": "A", "events": [
      {"change_type": "delete_crosswalk", "supercategory": "crosswalk_change", "City Coords": [5, 5]},
      {"change_type": "delete_crosswalk", "supercategory": "crosswalk_change", "polygon": [[0, 0], [1, 1]]},
      {"change_type": "lane_geometry_change", "supercategory": "lane_geometry_change",
       "change_endpoints": [{"type": "start", "City Coords": [0, 0]}, {"type": "end"}]}]}])",
                                              "ann.json");
  const AnnotatedLog& log = set.logs.at(0);
  ASSERT_EQ(log.events.size(), 3u);
  for (const ChangeEvent& e : log.events) EXPECT_FALSE(e.has_geometry);
  EXPECT_EQ(log.events[2].endpoints.size(), 1u);  // the point without City Coords is dropped
  // One warning per event without geometry, plus one for the dropped point.
  ASSERT_EQ(set.warnings.size(), 4u);
  EXPECT_EQ(set.warnings[0],
            "ann.json: entry 0 (log A): event 0: no usable geometry; kept for the log's "
            "category but never in range");
  EXPECT_EQ(set.warnings[2],
            "ann.json: entry 0 (log A): event 2: change_endpoints[1]: no 'City Coords'; point dropped");
  EXPECT_EQ(log_category(log), ChangeCategory::crosswalk_addition_and_lane_geometry);
}

TEST(Annotations, StructuralErrorsNameTheFileEntryAndLog) {
  EXPECT_EQ(error_of("[{"), error_of("[{")) << "deterministic";
  EXPECT_NE(error_of("[{").find("ann.json: not valid JSON"), std::string::npos);
  EXPECT_EQ(error_of(R"({"log_id": "A"})"),
            "ann.json: the annotations must be a JSON list of {log_id, events} records");
  EXPECT_EQ(error_of(R"([{"events": []}])"), "ann.json: entry 0: 'log_id' is missing");
  EXPECT_EQ(error_of(R"([{"log_id": 3, "events": []}])"), "ann.json: entry 0: 'log_id' must be a string");
  EXPECT_EQ(error_of(R"([{"log_id": "A"}])"),
            "ann.json: entry 0 (log A): 'events' is missing (use [] for a log without changes)");
  EXPECT_EQ(error_of(R"([{"log_id": "A", "events": [{"supercategory": "crosswalk_change",
            "change_type": "insert_crosswalk", "polygon": "x"}]}])"),
            "ann.json: entry 0 (log A): event 0: 'polygon' must be a list of [x, y] vertices");
  EXPECT_EQ(error_of(R"([{"log_id": "A", "events": [{"supercategory": "crosswalk_change",
            "change_type": "insert_crosswalk", "polygon": [[0, 0], [1, "y"], [2, 2]]}]}])"),
            "ann.json: entry 0 (log A): event 0: polygon vertex 1 must be a list of two numbers");
  EXPECT_EQ(error_of(R"([{"log_id": "A", "events": [{"supercategory": "crosswalk_change",
            "change_type": "repaint_crosswalk"}]}])"),
            "ann.json: entry 0 (log A): event 0: crosswalk change_type 'repaint_crosswalk' is neither "
            "insert_crosswalk nor delete_crosswalk");
  EXPECT_EQ(
      error_of(R"([{"log_id": "A", "events": [{"supercategory": "sign_change", "change_type": "x"}]}])"),
      "ann.json: entry 0 (log A): event 0: unknown supercategory 'sign_change'");
  EXPECT_EQ(error_of(R"([{"log_id": "A", "events": []}, {"log_id": "A", "events": []}])"),
            "ann.json: entry 1 (log A): duplicate log_id");
  EXPECT_EQ(error_of(R"([{"log_id": "A", "events": [{"supercategory": "lane_geometry_change",
            "change_type": "lane_geometry_change", "previous_type": 7}]}])"),
            "ann.json: entry 0 (log A): event 0: 'previous_type' must be a string");
  // Entry 12 of a longer list.
  std::string text = "[";
  for (int i = 0; i < 12; ++i) text += R"({"log_id": "L)" + std::to_string(i) + R"(", "events": []},)";
  text +=
      R"({"log_id": "X", "events": [{"supercategory": "lane_geometry_change", "change_type": "lane_geometry_change",
            "change_endpoints": [{"City Coords": [1]}]}]}])";
  EXPECT_EQ(error_of(text),
            "ann.json: entry 12 (log X): event 0: change_endpoints[0]: 'City Coords' must be a list "
            "of two numbers");
}

TEST(Annotations, MissingFileNamesThePath) {
  EXPECT_THROW(load_annotations("does/not/exist.json"), Error);
}

TEST(Annotations, RealValFileCounts) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const AnnotationSet set = load_annotations(data / "tbv_annotations" / "tbv_val_split_annotations.json");
  EXPECT_TRUE(set.warnings.empty()) << set.warnings.front();
  ASSERT_EQ(set.logs.size(), 111u);
  EXPECT_EQ(set.event_count(), 213u);
  std::size_t without_events = 0, with_previous_type = 0, comments = 0;
  std::map<WorldChangeType, int> world;
  std::map<MapChangeClass, int> map_side;
  std::map<ChangeCategory, int> categories;
  for (const AnnotatedLog& log : set.logs) {
    without_events += log.events.empty();
    comments += !log.comment.empty();
    ++categories[log_category(log)];
    for (const ChangeEvent& e : log.events) {
      EXPECT_TRUE(e.has_geometry);
      ++world[e.world_type];
      ++map_side[e.map_class];
      with_previous_type += e.previous_type.has_value();
      if (e.is_crosswalk()) {
        EXPECT_EQ(e.polygon.size(), 4u);
      }
    }
  }
  EXPECT_EQ(without_events, 6u);
  EXPECT_EQ(comments, 111u);  // 108 "_comment" + 3 "comment"
  EXPECT_EQ(world[WorldChangeType::lane_geometry_change], 147);
  EXPECT_EQ(world[WorldChangeType::delete_crosswalk], 46);
  EXPECT_EQ(world[WorldChangeType::insert_crosswalk], 20);
  EXPECT_EQ(map_side[ChangeType::InsertCrosswalk], 46);
  EXPECT_EQ(map_side[ChangeType::DeleteCrosswalk], 20);
  EXPECT_EQ(map_side[ChangeType::ChangeLaneMarkingColor], 147);
  // 72 lane events carry previous_type; one of them is the empty string, read as absent.
  EXPECT_EQ(with_previous_type, 71u);
  EXPECT_EQ(gps_key_counts(set), (std::array<std::size_t, 3>{128, 331, 12}));
  // Per-log categories, named from the map's side (docs/stages/labels.md): crosswalk_deletion
  // logs hold world-side inserts (the map lacks the crosswalk), crosswalk_addition logs world-side
  // deletes. Logs with any crosswalk deletion: 8 + 5 + 1 = 14, the logs of the 20 world-side
  // inserts; with any addition: 13 + 6 + 1 = 20, the logs of the 46 world-side deletes.
  EXPECT_EQ(categories[ChangeCategory::no_change], 6);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_addition], 13);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_deletion], 8);
  EXPECT_EQ(categories[ChangeCategory::lane_geometry], 72);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_addition_and_lane_geometry], 6);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_deletion_and_lane_geometry], 5);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_deletion_and_addition], 0);
  EXPECT_EQ(categories[ChangeCategory::crosswalk_deletion_addition_and_lane_geometry], 1);
  int logs_with_world_insert = 0, logs_with_world_delete = 0;
  for (const AnnotatedLog& log : set.logs) {
    const auto has = [&](WorldChangeType t) {
      return std::any_of(log.events.begin(), log.events.end(),
                         [&](const ChangeEvent& e) { return e.world_type == t; });
    };
    logs_with_world_insert += has(WorldChangeType::insert_crosswalk);
    logs_with_world_delete += has(WorldChangeType::delete_crosswalk);
  }
  EXPECT_EQ(logs_with_world_insert, 14);
  EXPECT_EQ(logs_with_world_delete, 20);
  const AnnotatedLog* first = set.find("iq1DbXgcmkBLNjBydqZ2b3uAVCESglqa__Summer_2020");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->comment, "new crosswalk paint, WDC");
  ASSERT_EQ(first->events.size(), 1u);
  // "New crosswalk paint" is a world-side insert: the map lacks it, a map-side deletion.
  EXPECT_EQ(log_category(*first), ChangeCategory::crosswalk_deletion);
  EXPECT_EQ(first->events[0].polygon[0], Eigen::Vector2d(4928.62, 5484.08));
}

}  // namespace
}  // namespace tbv
