#include "map/vector_map.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <functional>
#include <limits>

#include "core/error.h"
#include "core/files.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using V3 = Eigen::Vector3d;

constexpr const char* kMiamiLog = "gs1B8ZCv7DMi8cMt5aN5rSYjQidJXvGP__2020-07-21-Z1F0076";

fs::path map_archive(const fs::path& log_dir) {
  for (const auto& entry : fs::directory_iterator(log_dir / "map"))
    if (entry.path().filename().string().starts_with("log_map_archive_")) return entry.path();
  return {};
}

json point(double x, double y, double z) {
  return {{"x", x}, {"y", y}, {"z", z}};
}

json lane_json(std::int64_t id) {
  return {{"id", id},
          {"is_intersection", false},
          {"lane_type", "VEHICLE"},
          {"left_lane_boundary", json::array({point(0, 3, 1), point(10, 3, 1)})},
          {"right_lane_boundary", json::array({point(0, 0, 1), point(5, 0, 1), point(10, 0, 1)})},
          {"left_lane_mark_type", "DASHED_WHITE"},
          {"right_lane_mark_type", "SOLID_WHITE"},
          {"successors", json::array()},
          {"predecessors", json::array()},
          {"left_neighbor_id", nullptr},
          {"right_neighbor_id", nullptr}};
}

json crossing_json(std::int64_t id) {
  return {{"id", id},
          {"edge1", json::array({point(0, 0, 0), point(0, 8, 0)})},
          {"edge2", json::array({point(3, 0, 0), point(3, 8, 0)})}};
}

json area_json(std::int64_t id) {
  return {{"id", id}, {"area_boundary", json::array({point(0, 0, 0), point(10, 0, 0), point(10, 10, 0)})}};
}

json small_map() {
  json lanes = {{"1234", lane_json(1234)}, {"1235", lane_json(1235)}};
  lanes["1234"]["successors"] = {1235, 999999};  // 999999 is outside the map
  lanes["1234"]["left_neighbor_id"] = 1235;      // opposite-direction left neighbours name each other
  lanes["1235"]["left_neighbor_id"] = 1234;
  return {{"lane_segments", lanes},
          {"pedestrian_crossings", {{"7", crossing_json(7)}}},
          {"drivable_areas", {{"9", area_json(9)}}}};
}

std::string error_of(const std::string& text) {
  try {
    VectorMap::parse(text, "x.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string error_of(const json& j) {
  return error_of(j.dump());
}
std::string error_of(const char* text) {
  return error_of(std::string(text));
}

TEST(VectorMapReal, PittsburghCounts) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const VectorMap map = VectorMap::load_file(map_archive(data / "av2_sensor" / testing::kSampleLogId));
  ASSERT_EQ(map.lane_segments.size(), 183u);
  EXPECT_EQ(std::count_if(map.lane_segments.begin(), map.lane_segments.end(),
                          [](const LaneSegment& l) { return l.lane_type == LaneType::Vehicle; }),
            163);
  EXPECT_EQ(std::count_if(map.lane_segments.begin(), map.lane_segments.end(),
                          [](const LaneSegment& l) { return l.lane_type == LaneType::Bike; }),
            20);
  EXPECT_EQ(std::count_if(map.lane_segments.begin(), map.lane_segments.end(),
                          [](const LaneSegment& l) { return l.is_intersection; }),
            73);
  EXPECT_EQ(map.pedestrian_crossings.size(), 11u);
  EXPECT_EQ(map.drivable_areas.size(), 13u);
  int outside = 0;
  std::size_t predecessors = 0;
  for (const auto& lane : map.lane_segments) {
    for (std::int64_t s : lane.successors) outside += map.find_lane(s) == nullptr ? 1 : 0;
    predecessors += lane.predecessors.size();
    EXPECT_TRUE(std::is_sorted(lane.predecessors.begin(), lane.predecessors.end()));
  }
  EXPECT_EQ(outside, 21);
  EXPECT_EQ(predecessors, 219u);
  EXPECT_TRUE(std::is_sorted(map.lane_segments.begin(), map.lane_segments.end(),
                             [](const LaneSegment& a, const LaneSegment& b) { return a.id < b.id; }));

  const LaneSegment* first = map.find_lane(38109167);
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first, &map.lane_segments.front());
  EXPECT_EQ(first->left_boundary.size(), 2u);
  EXPECT_EQ(first->left_boundary[0], V3(5272.94, 2353.69, 70.51));
  EXPECT_EQ(first->successors, std::vector<std::int64_t>{38109400});
  EXPECT_EQ(first->predecessors, std::vector<std::int64_t>{38117100});
  EXPECT_EQ(first->left_neighbor, 38109519);
  EXPECT_FALSE(first->right_neighbor.has_value());
  EXPECT_EQ(first->left_mark, LaneMarkType::None);
  const PedestrianCrossing& crossing = map.pedestrian_crossings.back();
  EXPECT_EQ(crossing.id, 2356431);
  EXPECT_EQ(crossing.edge1[1], V3(5232.12, 2367.74, 69.33));
  EXPECT_EQ(map.find_lane(1), nullptr);
}

TEST(VectorMapReal, MiamiCountsAndRebuiltPredecessor) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const VectorMap map = VectorMap::load_file(map_archive(data / "tbv_maps" / kMiamiLog));
  ASSERT_EQ(map.lane_segments.size(), 3u);
  EXPECT_EQ(map.pedestrian_crossings.size(), 2u);
  ASSERT_EQ(map.drivable_areas.size(), 1u);
  EXPECT_EQ(map.drivable_areas[0].boundary.size(), 171u);
  EXPECT_NE(map.drivable_areas[0].boundary.front(), map.drivable_areas[0].boundary.back());  // open ring kept
  const LaneSegment& first = map.lane_segments.front();
  EXPECT_EQ(first.id, 93269421);
  EXPECT_EQ(first.left_boundary.size(), 3u);
  EXPECT_EQ(first.right_boundary.size(), 2u);
  EXPECT_EQ(first.left_mark, LaneMarkType::SolidYellow);
  EXPECT_EQ(first.right_mark, LaneMarkType::SolidWhite);
  EXPECT_EQ(first.right_neighbor, 93269520);
  // The file lists no predecessors at all; one in-map successor link gives one back.
  std::size_t predecessors = 0;
  for (const auto& lane : map.lane_segments) predecessors += lane.predecessors.size();
  EXPECT_EQ(predecessors, 1u);
}

TEST(VectorMapReal, BothMapsRoundTripThroughJsonText) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  for (const fs::path& log : {data / "av2_sensor" / testing::kSampleLogId, data / "tbv_maps" / kMiamiLog}) {
    const VectorMap map = VectorMap::load_file(map_archive(log));
    const std::string text = map.to_json_text();
    const VectorMap back = VectorMap::parse(text, "round-trip");
    EXPECT_TRUE(back == map) << log;
    EXPECT_EQ(back.to_json_text(), text);  // deterministic and stable
    EXPECT_EQ(map.to_json_text(), text);
  }
}

// rasterize.entity_order: file keeps the order of the keys in the text. The sample map lists its
// lanes by ascending id but its crossings and drivable areas descending (2356431, 2356430, ...).
TEST(VectorMapReal, FileOrderKeepsTheKeysOrderAndIdOrderSorts) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path file = map_archive(data / "av2_sensor" / testing::kSampleLogId);
  const VectorMap by_id = VectorMap::load_file(file);
  const VectorMap by_file = VectorMap::load_file(file, EntityOrder::file);
  const nlohmann::ordered_json ordered = nlohmann::ordered_json::parse(read_file(file));
  const auto keys = [&](const char* collection) {
    std::vector<std::int64_t> ids;
    for (const auto& [key, value] : ordered.at(collection).items()) ids.push_back(std::stoll(key));
    return ids;
  };
  const auto ids = [](const auto& entities) {
    std::vector<std::int64_t> out;
    for (const auto& e : entities) out.push_back(e.id);
    return out;
  };
  EXPECT_EQ(ids(by_file.pedestrian_crossings), keys("pedestrian_crossings"));
  EXPECT_EQ(ids(by_file.lane_segments), keys("lane_segments"));
  EXPECT_EQ(ids(by_file.drivable_areas), keys("drivable_areas"));
  ASSERT_EQ(by_file.pedestrian_crossings.size(), 11u);
  EXPECT_EQ(by_file.pedestrian_crossings.front().id, 2356431);
  EXPECT_GT(by_file.pedestrian_crossings.front().id, by_file.pedestrian_crossings.back().id);
  EXPECT_TRUE(std::is_sorted(by_id.pedestrian_crossings.begin(), by_id.pedestrian_crossings.end(),
                             [](const auto& a, const auto& b) { return a.id < b.id; }));
  // The same entities either way, and lookups work in file order.
  auto sorted = by_file;
  std::sort(sorted.pedestrian_crossings.begin(), sorted.pedestrian_crossings.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  std::sort(sorted.drivable_areas.begin(), sorted.drivable_areas.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  EXPECT_EQ(sorted.pedestrian_crossings, by_id.pedestrian_crossings);
  EXPECT_EQ(sorted.drivable_areas, by_id.drivable_areas);
  EXPECT_EQ(by_file.lane_segments, by_id.lane_segments);
  for (const LaneSegment& lane : by_id.lane_segments) ASSERT_NE(by_file.find_lane(lane.id), nullptr);
  EXPECT_EQ(parse_entity_order("file", "t"), EntityOrder::file);
  EXPECT_THROW(parse_entity_order("random", "t"), Error);
}

TEST(VectorMapParse, ToleratesTheRealQuirks) {
  json j = small_map();
  j.erase("pedestrian_crossings");  // missing: warn, empty
  const VectorMap map = VectorMap::parse(j.dump(), "x.json");
  EXPECT_TRUE(map.pedestrian_crossings.empty());
  const LaneSegment* a = map.find_lane(1234);
  const LaneSegment* b = map.find_lane(1235);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->successors, (std::vector<std::int64_t>{1235, 999999}));
  EXPECT_EQ(b->predecessors, std::vector<std::int64_t>{1234});  // rebuilt from 1234's successors
  EXPECT_EQ(a->left_neighbor, 1235);
  EXPECT_EQ(b->left_neighbor, 1234);
  EXPECT_EQ(map.drivable_areas[0].boundary.size(), 3u);
  // Predecessors from the file are merged, sorted, unique.
  json k = small_map();
  k["lane_segments"]["1235"]["predecessors"] = {77, 1234, 5, 77};
  EXPECT_EQ(VectorMap::parse(k.dump(), "x").find_lane(1235)->predecessors,
            (std::vector<std::int64_t>{5, 77, 1234}));
  // Integer coordinates and negative ids are fine.
  json n = small_map();
  n["lane_segments"] = {{"-496", lane_json(-496)}};
  n["lane_segments"]["-496"]["left_lane_boundary"][0] = {{"x", 1}, {"y", 2}, {"z", 3}};
  const VectorMap neg = VectorMap::parse(n.dump(), "x");
  EXPECT_EQ(neg.lane_segments[0].id, -496);
  EXPECT_EQ(neg.lane_segments[0].left_boundary[0], V3(1, 2, 3));
}

TEST(VectorMapParse, AllMarkTypesAndLaneTypesAreRead) {
  json j = small_map();
  json lanes = json::object();
  std::int64_t id = 100;
  for (LaneMarkType type : kAllLaneMarkTypes) {
    json lane = lane_json(id);
    lane["left_lane_mark_type"] = std::string(to_string(type));
    lane["lane_type"] = id % 3 == 0 ? "BUS" : id % 3 == 1 ? "BIKE" : "VEHICLE";
    lanes[std::to_string(id)] = lane;
    ++id;
  }
  j["lane_segments"] = lanes;
  const VectorMap map = VectorMap::parse(j.dump(), "x");
  ASSERT_EQ(map.lane_segments.size(), 15u);
  for (std::size_t i = 0; i < 15; ++i) EXPECT_EQ(map.lane_segments[i].left_mark, kAllLaneMarkTypes[i]);
  EXPECT_EQ(map.find_lane(102)->lane_type, LaneType::Bus);
  EXPECT_EQ(map.find_lane(103)->lane_type, LaneType::Bike);
  EXPECT_TRUE(VectorMap::parse(map.to_json_text(), "y") == map);
}

TEST(VectorMapParse, MalformedInputsNameTheFileAndEntity) {
  EXPECT_TRUE(error_of("{\"lane_segments\": ").starts_with("x.json: malformed JSON: "));
  EXPECT_TRUE(error_of("{\"lane_segments\": {}, \"drivable_areas\": {}, \"x\": NaN}")
                  .starts_with("x.json: malformed JSON"));
  EXPECT_EQ(error_of("[1, 2]"), "x.json: the vector map must be a JSON object");
  EXPECT_EQ(error_of("{\"drivable_areas\": {}}"), "x.json: missing top-level key 'lane_segments'");
  EXPECT_EQ(error_of("{\"lane_segments\": [], \"drivable_areas\": {}}"),
            "x.json: 'lane_segments' must be an object keyed by id");

  const auto with_lane = [](const std::function<void(json&)>& edit) {
    json j = small_map();
    edit(j["lane_segments"]["1234"]);
    return error_of(j);
  };
  EXPECT_EQ(with_lane([](json& l) { l["left_lane_mark_type"] = "FOO"; }),
            "x.json: lane 1234: unknown left_lane_mark_type 'FOO'");
  EXPECT_EQ(with_lane([](json& l) { l["right_lane_mark_type"] = 3; }),
            "x.json: lane 1234: 'right_lane_mark_type' must be a string");
  EXPECT_EQ(with_lane([](json& l) { l["lane_type"] = "TRAM"; }),
            "x.json: lane 1234: unknown lane_type 'TRAM'");
  EXPECT_EQ(with_lane([](json& l) { l.erase("successors"); }), "x.json: lane 1234: missing key 'successors'");
  EXPECT_EQ(with_lane([](json& l) { l["is_intersection"] = "yes"; }),
            "x.json: lane 1234: 'is_intersection' must be a boolean");
  EXPECT_EQ(with_lane([](json& l) { l["successors"] = {1.5}; }),
            "x.json: lane 1234: an entry of 'successors' must be an integer");
  EXPECT_EQ(with_lane([](json& l) { l["left_neighbor_id"] = "1235"; }),
            "x.json: lane 1234: 'left_neighbor_id' must be an integer");
  EXPECT_EQ(with_lane([](json& l) { l["left_lane_boundary"] = json::array({point(0, 0, 0)}); }),
            "x.json: lane 1234: left_lane_boundary has 1 point(s) (at least 2 needed)");
  EXPECT_EQ(with_lane([](json& l) { l["right_lane_boundary"][1].erase("z"); }),
            "x.json: lane 1234: a point of 'right_lane_boundary' lacks 'z'");
  EXPECT_EQ(with_lane([](json& l) { l["right_lane_boundary"][1]["y"] = "2"; }),
            "x.json: lane 1234: 'y' of a point of 'right_lane_boundary' must be a number");
  EXPECT_EQ(with_lane([](json& l) { l["id"] = 4321; }),
            "x.json: lane '1234': id 4321 does not match its key");
  EXPECT_EQ(with_lane([](json& l) { l["id"] = "1234"; }), "x.json: lane '1234': 'id' must be an integer");
  EXPECT_EQ(with_lane([](json& l) { l["successors"] = {18446744073709551615ULL}; }),
            "x.json: lane 1234: an entry of 'successors' 18446744073709551615 does not fit a 64-bit id");

  json bad_edge = small_map();
  bad_edge["pedestrian_crossings"]["7"]["edge1"].push_back(point(1, 1, 1));
  EXPECT_EQ(error_of(bad_edge), "x.json: pedestrian crossing 7: edge1 has 3 point(s) (expected 2)");
  json small_area = small_map();
  small_area["drivable_areas"]["9"]["area_boundary"].erase(0);
  EXPECT_EQ(error_of(small_area),
            "x.json: drivable area 9: area_boundary has 2 point(s) (at least 3 needed)");

  // A number too large for a double reads as infinity and is rejected as non-finite.
  std::string huge = small_map().dump();
  const std::string needle = "\"x\":10.0";
  ASSERT_NE(huge.find(needle), std::string::npos);
  huge.replace(huge.find(needle), needle.size(), "\"x\":1e999");
  const std::string huge_error = error_of(huge);
  EXPECT_TRUE(huge_error == "x.json: lane 1234: a point of 'left_lane_boundary' has a non-finite x" ||
              huge_error.starts_with("x.json: malformed JSON"))
      << huge_error;
}

TEST(LaneSegmentGeometry, PolygonAndCenterline) {
  const VectorMap map = VectorMap::parse(small_map().dump(), "x");
  const LaneSegment& lane = *map.find_lane(1234);
  const Polyline2 polygon = lane.polygon();
  // Right (3 points), left reversed (2), closed: 6 vertices.
  ASSERT_EQ(polygon.size(), 6u);
  EXPECT_EQ(polygon[0], Eigen::Vector2d(0, 0));
  EXPECT_EQ(polygon[2], Eigen::Vector2d(10, 0));
  EXPECT_EQ(polygon[3], Eigen::Vector2d(10, 3));
  EXPECT_EQ(polygon[4], Eigen::Vector2d(0, 3));
  EXPECT_EQ(polygon[5], polygon[0]);
  const Polyline3 centre = lane.centerline(11);
  ASSERT_EQ(centre.size(), 11u);
  for (std::size_t i = 0; i < 11; ++i) EXPECT_TRUE(centre[i].isApprox(V3(static_cast<double>(i), 1.5, 1.0)));
  const Polyline2 centre_xy = lane.centerline_xy(3);
  ASSERT_EQ(centre_xy.size(), 3u);
  EXPECT_TRUE(centre_xy[1].isApprox(Eigen::Vector2d(5, 1.5)));

  LaneSegment pivot = lane;
  pivot.left_boundary = {V3(0, 4, 0)};
  const Polyline3 pivot_centre = pivot.centerline(10);
  ASSERT_EQ(pivot_centre.size(), 3u);  // one midpoint per right-boundary vertex
  EXPECT_TRUE(pivot_centre[2].isApprox(V3(5, 2, 0.5)));

  const Polyline2 crossing = map.pedestrian_crossings[0].polygon();
  ASSERT_EQ(crossing.size(), 4u);
  EXPECT_EQ(crossing[1], Eigen::Vector2d(0, 8));
  EXPECT_EQ(crossing[2], Eigen::Vector2d(3, 8));
  EXPECT_EQ(crossing[3], Eigen::Vector2d(3, 0));
}

TEST(VectorMapIndex, FindLaneAndReindexAfterEditing) {
  VectorMap map = VectorMap::parse(small_map().dump(), "x");
  LaneSegment bike = map.lane_segments[0];
  bike.id = -500;
  bike.lane_type = LaneType::Bike;
  map.lane_segments.push_back(bike);
  // Stale index: still answers correctly.
  ASSERT_NE(map.find_lane(-500), nullptr);
  EXPECT_EQ(map.find_lane(-500)->lane_type, LaneType::Bike);
  map.reindex();
  EXPECT_EQ(map.find_lane(-500), &map.lane_segments[2]);
  EXPECT_EQ(map.find_lane(1235), &map.lane_segments[1]);
  EXPECT_EQ(map.find_lane(5), nullptr);
  map.lane_segments.push_back(bike);
  EXPECT_THROW(map.reindex(), Error);
}

TEST(VectorMapWrite, AvSchemaLayoutAndErrors) {
  const VectorMap map = VectorMap::parse(small_map().dump(), "x");
  const std::string text = map.to_json_text();
  const json j = json::parse(text);
  EXPECT_EQ(j["lane_segments"]["1234"]["id"], 1234);
  EXPECT_EQ(j["lane_segments"]["1234"]["left_lane_boundary"][1]["x"], 10.0);
  EXPECT_TRUE(j["lane_segments"]["1234"]["right_neighbor_id"].is_null());
  EXPECT_EQ(j["pedestrian_crossings"]["7"]["edge2"][1]["y"], 8.0);
  EXPECT_NE(text.find("{\"x\": 0.0, \"y\": 3.0, \"z\": 1.0}"), std::string::npos);  // Python json.dumps style
  VectorMap bad = map;
  bad.lane_segments[0].left_boundary[0].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(bad.to_json_text(), Error);
}

}  // namespace
}  // namespace tbv
