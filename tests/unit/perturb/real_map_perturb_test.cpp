// The six changes on the real sample map (7fab2350, Pittsburgh: 183 lanes, 11 crosswalks) at
// synthetic frame centres every 5 m along the log's pose trajectory (the log has only two
// LiDAR sweeps, so the ingest stage would give too few frames for these invariants).
#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>

#include "core/files.h"
#include "core/hash.h"
#include "geometry/polygon.h"
#include "log/calibration.h"
#include "perturb/frame_perturber.h"
#include "perturb/mark_substitution.h"
#include "render/map_rasterizer.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

struct Frame {
  std::int64_t timestamp_ns = 0;
  Eigen::Vector2d ego;
};

struct RealLog {
  VectorMap map;
  MapIndex index;
  std::vector<Frame> frames;
};

fs::path sample_log(const fs::path& data) {
  return data / "av2_sensor" / testing::kSampleLogId;
}

fs::path map_file(const fs::path& log) {
  for (const auto& entry : fs::directory_iterator(log / "map")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("log_map_archive_", 0) == 0 && entry.path().extension() == ".json") return entry.path();
  }
  return {};
}

/// Frame centres: the first pose, then every pose more than 5 m (2-D) from the last kept one.
std::vector<Frame> frames_every_5m(const PoseTable& poses) {
  std::vector<Frame> frames;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector2d xy = poses.poses()[i].translation().head<2>();
    if (frames.empty() || (xy - frames.back().ego).norm() > 5.0)
      frames.push_back({poses.timestamps()[i], xy});
  }
  return frames;
}

const RealLog& real_log(const fs::path& data) {
  static const RealLog log = [&] {
    RealLog out;
    out.map = VectorMap::load_file(map_file(sample_log(data)));
    out.index = MapIndex(out.map);
    out.frames = frames_every_5m(read_pose_table(sample_log(data) / "city_SE3_egovehicle.feather"));
    return out;
  }();
  return log;
}

const PerturbOptions kOptions;
const std::string kConfigHash = "test-config-hash";

LocalMap base_map(const RealLog& log, const Frame& f) {
  return LocalMap::build(log.map, f.ego, perturb_local_map_options(20.0, kOptions), &log.index);
}

std::vector<Perturbation> perturb(const RealLog& log, const Frame& f) {
  return perturb_frame(base_map(log, f), kOptions, testing::kSampleLogId, f.timestamp_ns, kConfigHash);
}

bool edited(const Perturbation& p, std::int64_t lane, BoundarySide side) {
  return std::find(p.edited_sides.begin(), p.edited_sides.end(), BoundaryRef{lane, side}) !=
         p.edited_sides.end();
}

LaneMarkType mark(const LaneSegment& lane, BoundarySide side) {
  return side == BoundarySide::Left ? lane.left_mark : lane.right_mark;
}

Polyline2 hull_of(const PedestrianCrossing& c) {
  return convex_hull(
      {c.edge1[0].head<2>(), c.edge1[1].head<2>(), c.edge2[0].head<2>(), c.edge2[1].head<2>()});
}

void check_delete_crosswalk(const LocalMap& base, const Perturbation& p) {
  std::size_t nearby = 0;
  for (const LocalCrossing& c : base.crossings) nearby += crossing_is_near(c.crossing, base.centre(), 15.0);
  if (!p.ok) {
    EXPECT_EQ(nearby, 0u);
    return;
  }
  ASSERT_EQ(p.map.crossings.size() + 1, base.crossings.size());
  const std::int64_t removed = p.entities.at(0);
  for (const LocalCrossing& c : p.map.crossings) EXPECT_NE(c.crossing.id, removed);
  const auto it = std::find_if(base.crossings.begin(), base.crossings.end(),
                               [&](const LocalCrossing& c) { return c.crossing.id == removed; });
  ASSERT_NE(it, base.crossings.end());
  EXPECT_TRUE(crossing_is_near(it->crossing, base.centre(), 15.0));
}

void check_insert_crosswalk(const LocalMap& base, const Perturbation& p) {
  if (!p.ok) return;
  ASSERT_EQ(p.map.crossings.size(), base.crossings.size() + 1);
  const PedestrianCrossing& c = p.map.crossings.back().crossing;
  const Eigen::Vector2d a = c.edge1[0].head<2>(), b = c.edge1[1].head<2>();
  const double width = (c.edge2[0] - c.edge1[0]).head<2>().norm();
  EXPECT_GE(width, 2.0 - 1e-9);
  EXPECT_LE(width, 4.0 + 1e-9);
  // Orthogonal to the lane tangent at the sampled waypoint (within 2 degrees).
  const LaneSegment& lane = base.find_lane(p.parameters.at("lane_id").get<std::int64_t>())->lane;
  const int k = p.parameters.at("k").get<int>();
  const Polyline2 centre = lane.centerline_xy(50);
  const Eigen::Vector2d tangent = (centre[k + 1] - centre[k - 1]).normalized();
  EXPECT_LT(std::abs((b - a).normalized().dot(tangent)), std::sin(2.0 * M_PI / 180.0));
  EXPECT_NEAR(((c.edge2[0] - c.edge1[0]).head<2>() / width).dot(tangent), 1.0, 1e-9);
  // Through the waypoint and inside the road region (the union of the local lane polygons).
  EXPECT_LT(point_to_segment_distance(centre[k], a, b), 1e-6);
  const Eigen::Vector2d mid = 0.5 * (a + b);
  EXPECT_TRUE(std::any_of(base.lanes.begin(), base.lanes.end(),
                          [&](const LocalLane& l) { return point_in_polygon(mid, l.lane.polygon()); }));
  for (const LocalCrossing& other : base.crossings)
    EXPECT_LT(convex_iou(hull_of(c), hull_of(other.crossing)), 0.05);
}

void check_retype(const LocalMap& base, const Perturbation& p, bool colour) {
  if (!p.ok) return;
  const auto old_type = *parse_lane_mark_type(p.parameters.at("seed_mark_type").get<std::string>());
  const auto new_type = *parse_lane_mark_type(p.parameters.at("new_mark_type").get<std::string>());
  // The edit belongs to the class that made it, and to no other (one class per distinct edit).
  EXPECT_EQ(mark_edit_class(old_type, new_type, kOptions.structure_change_allows_implicit),
            colour ? ChangeType::ChangeLaneMarkingColor : ChangeType::ChangeLaneBoundaryDashSolid);
  ASSERT_EQ(p.map.lanes.size(), base.lanes.size());
  for (std::size_t i = 0; i < base.lanes.size(); ++i)
    for (const BoundarySide side : {BoundarySide::Left, BoundarySide::Right}) {
      const LaneSegment& was = base.lanes[i].lane;
      const LaneSegment& now = p.map.lanes[i].lane;
      EXPECT_EQ(mark(now, side), edited(p, was.id, side) ? new_type : mark(was, side)) << was.id;
    }
}

void check_delete_marking(const LocalMap& base, const Perturbation& p) {
  if (!p.ok) return;
  ASSERT_EQ(p.map.lanes.size(), base.lanes.size());
  for (const LocalLane& lane : p.map.lanes) {
    EXPECT_EQ(lane.render_left, !edited(p, lane.lane.id, BoundarySide::Left));
    EXPECT_EQ(lane.render_right, !edited(p, lane.lane.id, BoundarySide::Right));
    EXPECT_EQ(lane.lane, base.find_lane(lane.lane.id)->lane);
  }
  // The seed marking is painted.
  EXPECT_NE(p.parameters.at("seed_mark_type"), "NONE");
}

void check_bike_lane(const LocalMap& base, const Perturbation& p) {
  if (!p.ok) return;
  for (const std::int64_t id : p.parameters.at("path").get<std::vector<std::int64_t>>()) {
    EXPECT_FALSE(base.find_lane(id)->lane.right_neighbor.has_value()) << "lane " << id << " is not rightmost";
    EXPECT_EQ(p.map.find_lane(id)->lane.lane_type, base.find_lane(id)->lane.lane_type);
  }
  int bikes = 0;
  for (const LocalLane& lane : p.map.lanes) bikes += lane.lane.lane_type == LaneType::Bike;
  EXPECT_EQ(bikes, static_cast<int>(p.parameters.at("path").size()));
}

/// Pixels where the negative differs from the positive, outside the change box grown by 1 m.
int changes_outside_box(const cv::Mat& positive, const cv::Mat& negative, const Perturbation& p,
                        const BevCanvas& canvas) {
  cv::Mat diff;
  cv::absdiff(positive, negative, diff);
  const Eigen::Vector2d lo = canvas.city_to_pixel(p.change_box.min() - Eigen::Vector2d(1.0, 1.0));
  const Eigen::Vector2d hi = canvas.city_to_pixel(p.change_box.max() + Eigen::Vector2d(1.0, 1.0));
  const double c0 = std::min(lo.x(), hi.x()), c1 = std::max(lo.x(), hi.x());
  const double r0 = std::min(lo.y(), hi.y()), r1 = std::max(lo.y(), hi.y());
  int outside = 0;
  for (int r = 0; r < diff.rows; ++r)
    for (int c = 0; c < diff.cols; ++c) {
      const cv::Vec3b d = diff.at<cv::Vec3b>(r, c);
      if ((d[0] | d[1] | d[2]) != 0 && (c < c0 || c > c1 || r < r0 || r > r1)) ++outside;
    }
  return outside;
}

TEST(RealMapPerturb, SampleTrajectoryHasFrames) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  EXPECT_EQ(log.map.lane_segments.size(), 183u);
  EXPECT_EQ(log.map.pedestrian_crossings.size(), 11u);
  EXPECT_GE(log.frames.size(), 5u);
  std::cout << "frames every 5 m: " << log.frames.size() << "\n";
}

TEST(RealMapPerturb, InvariantsOnEveryFrame) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  for (const Frame& f : log.frames) {
    SCOPED_TRACE(f.timestamp_ns);
    const LocalMap base = base_map(log, f);
    const auto changes = perturb(log, f);
    ASSERT_EQ(changes.size(), kSyntheticChanges.size());
    for (const Perturbation& p : changes) {
      EXPECT_EQ(p.ok, p.reason.empty());
      EXPECT_LE(p.attempts, kOptions.max_attempts);
      if (p.ok) {
        EXPECT_FALSE(p.change_box.isEmpty());
      }
      switch (p.type) {
        case ChangeType::DeleteCrosswalk: check_delete_crosswalk(base, p); break;
        case ChangeType::InsertCrosswalk: check_insert_crosswalk(base, p); break;
        case ChangeType::ChangeLaneMarkingColor: check_retype(base, p, true); break;
        case ChangeType::ChangeLaneBoundaryDashSolid: check_retype(base, p, false); break;
        case ChangeType::DeleteLaneMarking: check_delete_marking(base, p); break;
        case ChangeType::AddBikeLane: check_bike_lane(base, p); break;
        case ChangeType::NoChange: ADD_FAILURE(); break;
        default: break;  // a type without its own check here gets the generic ones above
      }
    }
  }
}

// The paper's rule (default) and the reference's painted-only rule on every frame of the real
// map: each colour and dash/solid edit is filed under exactly one class, NONE -> SOLID_WHITE /
// DASHED_WHITE only ever as a dash/solid change under the paper's rule, and the reference's rule
// never takes an implicit boundary for the dash/solid change (its colour change still does).
TEST(RealMapPerturb, EveryMarkingEditHasOneClassUnderBothRules) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  for (const bool implicit : {true, false}) {
    PerturbOptions options;
    options.structure_change_allows_implicit = implicit;
    int implicit_structure = 0, implicit_colour = 0, edits = 0;
    for (const Frame& f : log.frames) {
      const LocalMap base =
          LocalMap::build(log.map, f.ego, perturb_local_map_options(20.0, options), &log.index);
      for (std::uint64_t seed = 0; seed < 8; ++seed)
        for (const ChangeType type :
             {ChangeType::ChangeLaneMarkingColor, ChangeType::ChangeLaneBoundaryDashSolid}) {
          const Perturbation p = apply_change(type, base, options, seed);
          if (!p.ok) continue;
          ++edits;
          const auto from = *parse_lane_mark_type(p.parameters.at("seed_mark_type").get<std::string>());
          const auto to = *parse_lane_mark_type(p.parameters.at("new_mark_type").get<std::string>());
          EXPECT_EQ(mark_edit_class(from, to, implicit), type) << to_string(from) << " -> " << to_string(to);
          if (from != LaneMarkType::None) continue;
          if (type == ChangeType::ChangeLaneBoundaryDashSolid) {
            ++implicit_structure;
            EXPECT_TRUE(implicit) << "the reference's rule takes painted markings only";
          } else {
            ++implicit_colour;
            if (implicit) {
              EXPECT_TRUE(to != LaneMarkType::SolidWhite && to != LaneMarkType::DashedWhite) << to_string(to);
            }
          }
        }
    }
    EXPECT_GT(edits, 0);
    // The sample map's implicit boundaries are common enough that both classes meet them.
    if (implicit) {
      EXPECT_GT(implicit_structure, 0);
    }
    EXPECT_GT(implicit_colour, 0);
    std::cout << (implicit ? "paper" : "reference") << " rule: " << edits << " edits, " << implicit_structure
              << " dash/solid and " << implicit_colour << " colour edits of implicit boundaries\n";
  }
}

TEST(RealMapPerturb, NegativesDifferOnlyNearTheChange) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  const MapRasterizer rasterizer;
  // A spread of frames (rendering 7 rasters per frame is the slow part).
  const std::size_t step = std::max<std::size_t>(1, log.frames.size() / 6);
  int compared = 0;
  for (std::size_t i = 0; i < log.frames.size(); i += step) {
    const Frame& f = log.frames[i];
    SCOPED_TRACE(f.timestamp_ns);
    const BevCanvas canvas(f.ego);
    const LocalMap base = base_map(log, f);
    const cv::Mat positive = rasterizer.render(base, canvas);
    for (const Perturbation& p : perturb(log, f)) {
      if (!p.ok) continue;
      const cv::Mat negative = rasterizer.render(p.map, canvas);
      EXPECT_GT(cv::norm(positive, negative, cv::NORM_L1), 0.0) << to_string(p.type) << " changed no pixel";
      EXPECT_EQ(changes_outside_box(positive, negative, p, canvas), 0) << to_string(p.type);
      ++compared;
    }
  }
  EXPECT_GT(compared, 0);
}

// tbv-perturb redraws a negative only in its dirty rows over the positive: on every frame and
// every change type that must equal the full render of the negative, pixel for pixel.
TEST(RealMapPerturb, RowRenderedNegativesEqualFullRenders) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  const MapRasterizer rasterizer;
  std::map<ChangeType, int> compared;
  double rows_redrawn = 0.0;
  for (const Frame& f : log.frames) {
    SCOPED_TRACE(f.timestamp_ns);
    const BevCanvas canvas(f.ego);
    const cv::Mat positive = rasterizer.render(base_map(log, f), canvas);
    for (const Perturbation& p : perturb(log, f)) {
      if (!p.ok) continue;
      const cv::Range rows = dirty_rows(p, canvas);
      const cv::Mat full = rasterizer.render(p.map, canvas);
      const cv::Mat redrawn = rasterizer.render_rows(p.map, canvas, positive, rows);
      EXPECT_EQ(cv::norm(full, redrawn, cv::NORM_INF), 0.0)
          << to_string(p.type) << " rows " << rows.start << ".." << rows.end;
      ++compared[p.type];
      rows_redrawn += rows.size();
    }
  }
  for (const ChangeType type : kSyntheticChanges) EXPECT_GT(compared[type], 0) << to_string(type);
  int total = 0;
  for (const auto& [type, n] : compared) total += n;
  std::cout << total << " negatives compared, " << 100.0 * rows_redrawn / (total * 2001.0)
            << " % of the rows redrawn on average\n";
}

TEST(RealMapPerturb, SameResultsWhateverTheThreadsAndOrder) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  const auto sidecars = [&](const Frame& f) {
    std::string out;
    for (const Perturbation& p : perturb(log, f))
      out += sidecar_json(p, testing::kSampleLogId, f.timestamp_ns, f.ego).dump();
    return out;
  };
  std::vector<std::string> serial(log.frames.size()), parallel(log.frames.size());
  for (std::size_t i = log.frames.size(); i-- > 0;) serial[i] = sidecars(log.frames[i]);
  oneapi::tbb::task_arena arena(2);
  arena.execute([&] {
    oneapi::tbb::parallel_for(std::size_t{0}, log.frames.size(),
                              [&](std::size_t i) { parallel[i] = sidecars(log.frames[i]); });
  });
  EXPECT_EQ(serial, parallel);
}

TEST(RealMapPerturb, YieldsArePlausible) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const RealLog& log = real_log(data);
  PerturbYields yields;
  for (const Frame& f : log.frames) yields.add_frame(perturb(log, f));
  std::cout << "yields on the 7fab2350 trajectory (paper, App. J: delete marking 78.2%, colour 98.8%, "
               "dash/solid 78.3%, bike 84.8%, delete crosswalk 37.9%, insert crosswalk 91.2%)\n"
            << yields.table();
  for (const ChangeType type : kSyntheticChanges)
    for (const auto& [reason, n] : yields.impossible_reasons(type))
      std::cout << "  " << to_string(type) << " impossible x" << n << ": " << reason << "\n";
  EXPECT_EQ(yields.frames(), static_cast<int>(log.frames.size()));
  // A dense urban map: the marking changes are possible on most frames.
  EXPECT_GT(yields.share(ChangeType::ChangeLaneMarkingColor), 0.5);
  EXPECT_GT(yields.share(ChangeType::InsertCrosswalk), 0.5);
}

}  // namespace
}  // namespace tbv
