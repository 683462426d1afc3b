// Frame labels (duality, first-event rule, categories, both rules), ego-view visibility and the
// JSON output (docs/method.md §9.1-9.4).
#include "labels/frame_labels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/files.h"
#include "labels/scoring.h"
#include "test_support.h"

namespace tbv {
namespace {

// World insert crosswalk far away, a near world insert crosswalk, a near lane change, a near
// world delete crosswalk; all at known places.
constexpr const char* kLog = R"([{"log_id": "L", "events": [
  {"supercategory": "lane_geometry_change", "change_type": "lane_geometry_change",
   "previous_type": "DASHED_WHITE", "new_type": "SOLID_WHITE",
   "change_endpoints": [{"type": "start", "City Coords": [500, 0]}, {"type": "end", "City Coords": [510, 0]}]},
  {"supercategory": "crosswalk_change", "change_type": "insert_crosswalk",
   "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]]},
  {"supercategory": "lane_geometry_change", "change_type": "lane_geometry_change",
   "change_endpoints": [{"type": "start", "City Coords": [-10, 0]}, {"type": "middle", "City Coords": [0, 0]},
                        {"type": "end", "City Coords": [0, -10]}]},
  {"supercategory": "crosswalk_change", "change_type": "delete_crosswalk",
   "polygon": [[100, 100], [110, 100], [110, 110], [100, 110]]}]},
  {"log_id": "Empty", "events": []}])";

TEST(ChangeClasses, DualityAndIndices) {
  EXPECT_EQ(map_side_class(WorldChangeType::insert_crosswalk), ChangeType::DeleteCrosswalk);
  EXPECT_EQ(map_side_class(WorldChangeType::delete_crosswalk), ChangeType::InsertCrosswalk);
  EXPECT_EQ(map_side_class(WorldChangeType::lane_geometry_change), ChangeType::ChangeLaneMarkingColor);
  EXPECT_EQ(class_index(ChangeType::NoChange), 0);
  EXPECT_EQ(class_index(ChangeType::DeleteCrosswalk), 1);
  EXPECT_EQ(class_index(ChangeType::InsertCrosswalk), 2);
  EXPECT_EQ(class_index(ChangeType::ChangeLaneMarkingColor), 3);
  EXPECT_EQ(class_index(ChangeType::DeleteLaneMarking), 4);
  EXPECT_EQ(class_index(ChangeType::AddBikeLane), 5);
  EXPECT_EQ(class_index(ChangeType::ChangeLaneBoundaryDashSolid), 6);
  EXPECT_EQ(map_change_class_name(ChangeType::ChangeLaneBoundaryDashSolid),
            "change_lane_boundary_dash_solid");
  EXPECT_EQ(map_change_class_from_name("add_bike_lane"), ChangeType::AddBikeLane);
  EXPECT_EQ(map_change_class_from_index(kMapChangeClassCount), std::nullopt);
}

TEST(ChangeClasses, CategoriesAreMapSideFlagCombinations) {
  EXPECT_EQ(category_from_flags(false, false, false), ChangeCategory::no_change);
  EXPECT_EQ(category_from_flags(true, false, false), ChangeCategory::crosswalk_deletion);
  EXPECT_EQ(category_from_flags(false, true, false), ChangeCategory::crosswalk_addition);
  EXPECT_EQ(category_from_flags(false, false, true), ChangeCategory::lane_geometry);
  EXPECT_EQ(category_from_flags(true, false, true), ChangeCategory::crosswalk_deletion_and_lane_geometry);
  EXPECT_EQ(category_from_flags(false, true, true), ChangeCategory::crosswalk_addition_and_lane_geometry);
  EXPECT_EQ(category_from_flags(true, true, false), ChangeCategory::crosswalk_deletion_and_addition);
  EXPECT_EQ(category_from_flags(true, true, true),
            ChangeCategory::crosswalk_deletion_addition_and_lane_geometry);
}

TEST(FrameLabels, FirstInRangeEventInAnnotationOrderGivesTheClass) {
  const AnnotationSet set = parse_annotations(kLog, "mem");
  const FrameLabel f = label_frame(set.find("L"), "L", 42, {3, 5});
  ASSERT_EQ(f.events.size(), 4u);
  EXPECT_FALSE(f.events[0].in_range_reference);
  EXPECT_TRUE(f.events[1].in_range_reference);  // inside the crosswalk: ring distance 3
  EXPECT_DOUBLE_EQ(f.events[1].distances.euclidean_m, 3.0);
  EXPECT_TRUE(f.events[2].in_range_reference);  // 5 m from the lane corner's arm
  EXPECT_FALSE(f.events[3].in_range_reference);
  for (const RuleLabel* r : {&f.reference, &f.paper}) {
    EXPECT_FALSE(r->is_match);
    EXPECT_EQ(r->map_class, ChangeType::DeleteCrosswalk);  // world insert -> map delete
    EXPECT_EQ(r->first_event, std::optional<std::size_t>(1));
    EXPECT_EQ(r->category, ChangeCategory::crosswalk_deletion_and_lane_geometry);
  }
  EXPECT_EQ(f.log_category, ChangeCategory::crosswalk_deletion_addition_and_lane_geometry);
}

TEST(FrameLabels, TheRulesDisagreeAtFifteenFifteenFromALaneCorner) {
  const AnnotationSet set = parse_annotations(R"([{"log_id": "L", "events": [
    {"supercategory": "lane_geometry_change", "change_type": "lane_geometry_change", "change_endpoints": [
      {"City Coords": [-10, 0]}, {"City Coords": [0, 0]}, {"City Coords": [0, -10]}]}]}])",
                                              "mem");
  const FrameLabel f = label_frame(set.find("L"), "L", 1, {15, 15});
  EXPECT_TRUE(f.reference.is_match);
  EXPECT_EQ(f.reference.map_class, ChangeType::NoChange);
  EXPECT_EQ(f.reference.category, ChangeCategory::no_change);
  EXPECT_FALSE(f.paper.is_match);
  EXPECT_EQ(f.paper.map_class, ChangeType::ChangeLaneMarkingColor);
  EXPECT_EQ(f.paper.category, ChangeCategory::lane_geometry);
}

TEST(FrameLabels, DiagonalTwentyFiveMetresFromACrosswalkIsNoChange) {
  const AnnotationSet set = parse_annotations(R"([{"log_id": "L", "events": [
    {"supercategory": "crosswalk_change", "change_type": "delete_crosswalk",
     "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]]}]}])",
                                              "mem");
  const FrameLabel out = label_frame(set.find("L"), "L", 1, {35, 35});
  EXPECT_TRUE(out.reference.is_match);
  EXPECT_TRUE(out.paper.is_match);
  const FrameLabel in = label_frame(set.find("L"), "L", 1, {29.9, -5});  // l-inf 19.9, Euclidean 20.5
  EXPECT_TRUE(in.reference.is_match);
  EXPECT_FALSE(in.paper.is_match);
  EXPECT_EQ(in.paper.map_class, ChangeType::InsertCrosswalk);  // world delete -> map insert
  EXPECT_EQ(in.paper.category, ChangeCategory::crosswalk_addition);
}

TEST(FrameLabels, UnannotatedLogIsNoChange) {
  const FrameLabel f = label_frame(nullptr, "Unknown", 7, {0, 0});
  EXPECT_TRUE(f.reference.is_match);
  EXPECT_TRUE(f.events.empty());
  EXPECT_EQ(f.log_category, ChangeCategory::no_change);
}

// The front-centre camera looking along ego +x, mounted 1.6 m ahead at 1.4 m height.
PinholeCamera front_center() {
  Eigen::Matrix3d axes;  // camera x = ego -y (right), y = ego -z (down), z = ego +x (forward)
  axes << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return PinholeCamera("ring_front_center", 1550, 2048, 1776.04, 1776.04, 778.0, 1013.5,
                       SE3(axes, Eigen::Vector3d(1.6, 0, 1.4)));
}

ChangeEvent crosswalk_at(double x0) {
  ChangeEvent e;
  e.world_type = WorldChangeType::delete_crosswalk;
  e.map_class = map_side_class(e.world_type);
  e.polygon = {{x0, -2}, {x0 + 3, -2}, {x0 + 3, 2}, {x0, 2}};
  e.has_geometry = true;
  return e;
}

TEST(Visibility, SamplesFollowTheReferenceCount) {
  // Closed ring of a 3 x 4 rectangle: perimeter 14 m -> floor(14 / 0.1) + 1 = 141 samples.
  const Polyline2 samples = visibility_samples_xy(crosswalk_at(10), 0.10);
  ASSERT_EQ(samples.size(), 141u);
  EXPECT_TRUE(samples.front().isApprox(samples.back()));
  EXPECT_NEAR((samples[1] - samples[0]).norm(), 0.1, 1e-9);
}

TEST(Visibility, AheadIsVisibleBehindIsNotAndDepthTestCanVeto) {
  const PinholeCamera camera = front_center();
  const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0));
  EXPECT_TRUE(event_visible(crosswalk_at(10), pose, camera));
  EXPECT_FALSE(event_visible(crosswalk_at(-10), pose, camera));
  VisibilityOptions occluded;
  occluded.depth_test = [](const Eigen::Vector3d& p, double, double) { return p.z() < 11.0; };
  EXPECT_TRUE(event_visible(crosswalk_at(10), pose, camera, occluded));   // the near edge passes
  EXPECT_FALSE(event_visible(crosswalk_at(20), pose, camera, occluded));  // all samples beyond 11 m
  // Turning the car around (yaw 180 deg about its position) swaps the answers.
  const SE3 turned(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                   Eigen::Vector3d::Zero());
  EXPECT_FALSE(event_visible(crosswalk_at(10), turned, camera));
  EXPECT_TRUE(event_visible(crosswalk_at(-10), turned, camera));
}

TEST(Visibility, HeightsComeFromTheRasterElseTheEgoOrigin) {
  // 20 x 20 cells of 1 m (identity Sim2), all 2.5 m high.
  const GroundRaster raster(20, 20, std::vector<float>(400, 2.5f), Sim2());
  const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 7.0));
  VisibilityOptions with_raster;
  with_raster.ground = &raster;
  const Polyline3 inside = visibility_samples_city(crosswalk_at(10), pose, with_raster);
  // Samples with y <= -1 fall outside the raster (unknown) and take the ego height; the raster
  // lookup truncates toward zero, so -1 < y < 0 still reads row 0.
  for (const auto& p : inside) {
    if (std::abs(p.y() + 1.0) < 1e-9) continue;  // on the cell edge
    EXPECT_DOUBLE_EQ(p.z(), p.y() > -1.0 ? 2.5 : 7.0) << p.transpose();
  }
  for (const auto& p : visibility_samples_city(crosswalk_at(10), pose, {})) EXPECT_DOUBLE_EQ(p.z(), 7.0);
}

TEST(Visibility, EgoViewLabelsRequireVisibility) {
  const AnnotationSet set = parse_annotations(R"([{"log_id": "L", "events": [
    {"supercategory": "crosswalk_change", "change_type": "insert_crosswalk", "polygon": [[-8, -2], [-5, -2], [-5, 2], [-8, 2]]},
    {"supercategory": "crosswalk_change", "change_type": "delete_crosswalk", "polygon": [[8, -2], [11, -2], [11, 2], [8, 2]]}]}])",
                                              "mem");
  const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const FrameLabel bev = label_frame(set.find("L"), "L", 1, {0, 0});
  EXPECT_EQ(bev.reference.map_class, ChangeType::DeleteCrosswalk);  // the one behind comes first
  const FrameLabel ego = label_frame_ego_view(set.find("L"), "L", 1, pose, front_center());
  EXPECT_TRUE(ego.visibility_evaluated);
  EXPECT_EQ(ego.events[0].visible, std::optional<bool>(false));
  EXPECT_EQ(ego.events[1].visible, std::optional<bool>(true));
  EXPECT_EQ(ego.reference.map_class, ChangeType::InsertCrosswalk);
  EXPECT_EQ(ego.reference.first_event, std::optional<std::size_t>(1));
  EXPECT_EQ(ego.reference.category, ChangeCategory::crosswalk_addition);
}

TEST(FrameLabelsJson, SchemaValuesAndDeterminism) {
  const AnnotationSet set = parse_annotations(kLog, "mem");
  const std::vector<FrameLabel> frames = {label_frame(set.find("L"), "L", 315000000000000001, {3, 5}),
                                          label_frame(set.find("Empty"), "Empty", 2, {0, 0})};
  const nlohmann::json j = frame_labels_to_json(frames, set);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 2u);
  const nlohmann::json& f = j[0];
  EXPECT_EQ(f["log_id"], "L");
  EXPECT_EQ(f["timestamp_ns"].get<std::int64_t>(), 315000000000000001);
  EXPECT_EQ(f["is_match_reference"], false);
  EXPECT_EQ(f["class_index_reference"], 1);
  EXPECT_EQ(f["class_name_paper"], "delete_crosswalk");
  EXPECT_EQ(f["first_event_reference"], 1);
  EXPECT_EQ(f["category_reference"], "crosswalk_deletion_and_lane_geometry");
  EXPECT_EQ(f["log_category"], "crosswalk_deletion_addition_and_lane_geometry");
  EXPECT_EQ(f["visibility_evaluated"], false);
  ASSERT_EQ(f["events"].size(), 4u);
  const nlohmann::json& lane0 = f["events"][0];
  EXPECT_EQ(lane0["world_change_type"], "lane_geometry_change");
  EXPECT_EQ(lane0["map_class_index"], 3);
  EXPECT_EQ(lane0["previous_type"], "DASHED_WHITE");
  EXPECT_EQ(lane0["new_type"], "SOLID_WHITE");
  EXPECT_TRUE(f["events"][2]["previous_type"].is_null());
  EXPECT_FALSE(f["events"][1].contains("previous_type"));
  EXPECT_EQ(f["events"][1]["distance_m"], 3.0);
  EXPECT_EQ(f["events"][1]["polygon_distance_m"], 0.0);
  EXPECT_EQ(f["events"][1]["linf_distance_m"], 0.0);
  EXPECT_TRUE(f["events"][1]["visible"].is_null());
  EXPECT_EQ(j[1]["is_match_paper"], true);
  EXPECT_EQ(j[1]["class_index_paper"], 0);
  EXPECT_TRUE(j[1]["first_event_paper"].is_null());
  EXPECT_EQ(j[1]["category_paper"], "no_change");

  // Written twice: byte-identical; and readable by the scorer.
  testing::ScratchDir dir;
  write_frame_labels(dir / "a.json", frames, set);
  write_frame_labels(dir / "b.json", frames, set);
  EXPECT_EQ(read_file(dir / "a.json"), read_file(dir / "b.json"));
  const auto labels = load_scoring_labels(dir / "a.json");
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_FALSE(labels[0].is_match_reference);
  EXPECT_EQ(labels[0].class_index_paper, 1);
  EXPECT_EQ(labels[0].timestamp_ns, 315000000000000001);
  EXPECT_TRUE(labels[1].is_match_paper);
}

TEST(FrameLabelsJson, EventWithoutGeometryHasNullDistances) {
  const AnnotationSet set = parse_annotations(
      R"([{"log_id": "L", "events": [{"supercategory": "crosswalk_change", "change_type": "insert_crosswalk"}]}])",
      "mem");
  const nlohmann::json f = frame_labels_to_json(label_frame(set.find("L"), "L", 1, {0, 0}), set.find("L"));
  EXPECT_EQ(f["events"][0]["has_geometry"], false);
  EXPECT_TRUE(f["events"][0]["distance_m"].is_null());
  EXPECT_EQ(f["is_match_reference"], true);
  EXPECT_EQ(f["log_category"], "crosswalk_deletion");
}

TEST(FrameLabels, RealLogFrameInsideItsCrosswalk) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const AnnotationSet set = load_annotations(data / "tbv_annotations" / "tbv_val_split_annotations.json");
  const char* id = "iq1DbXgcmkBLNjBydqZ2b3uAVCESglqa__Summer_2020";
  // The event's "City Coords" centre (4924.16, 5483.8) lies inside its polygon.
  const FrameLabel at = label_frame(set.find(id), id, 1, {4924.16, 5483.8});
  EXPECT_EQ(at.reference.map_class, ChangeType::DeleteCrosswalk);
  EXPECT_EQ(at.paper.map_class, ChangeType::DeleteCrosswalk);
  EXPECT_DOUBLE_EQ(at.events[0].distances.linf_m, 0.0);
  EXPECT_GT(at.events[0].distances.euclidean_m, 0.0);
  EXPECT_EQ(at.log_category, ChangeCategory::crosswalk_deletion);
  const FrameLabel far = label_frame(set.find(id), id, 2, {4924.16 + 40, 5483.8});
  EXPECT_TRUE(far.reference.is_match);
  EXPECT_TRUE(far.paper.is_match);
}

}  // namespace
}  // namespace tbv
