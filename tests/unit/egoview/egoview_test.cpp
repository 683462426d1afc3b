// Hand-made ego-view scenes with a known camera: a camera 1.5 m above flat ground (z = 0, no
// ground raster), looking along ego +x, identity pose (city = ego).
#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <cmath>
#include <set>

#include "egoview/change_gate.h"
#include "egoview/depth_map.h"
#include "egoview/ego_geometry.h"
#include "egoview/egoview_renderer.h"
#include "egoview/triangle_raster.h"

namespace tbv {
namespace {

constexpr double kCameraHeight = 1.5;

PinholeCamera forward_camera(int width, int height, double f) {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);  // camera x (right) = ego -y
  R.col(1) = Eigen::Vector3d(0, 0, -1);  // camera y (down) = ego -z
  R.col(2) = Eigen::Vector3d(1, 0, 0);   // optical axis = ego +x
  return PinholeCamera("ring_front_center", width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0,
                       SE3(R, Eigen::Vector3d(0, 0, kCameraHeight)));
}

/// A lane between y = left_y and y = right_y from x0 to x1 (travel along +x).
LocalLane straight_lane(std::int64_t id, double x0, double x1, double left_y, double right_y,
                        LaneMarkType left, LaneMarkType right) {
  LocalLane l;
  l.lane.id = id;
  l.lane.left_boundary = {{x0, left_y, 0.0}, {x1, left_y, 0.0}};
  l.lane.right_boundary = {{x0, right_y, 0.0}, {x1, right_y, 0.0}};
  l.lane.left_mark = left;
  l.lane.right_mark = right;
  return l;
}

DrivableArea square_area(double half) {
  DrivableArea a;
  a.id = 1;
  a.boundary = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  return a;
}

bool is(const cv::Mat& image, int col, int row, Rgb c) {
  const cv::Vec3b& p = image.at<cv::Vec3b>(row, col);
  return p[0] == c.r && p[1] == c.g && p[2] == c.b;
}

int count_in_row(const cv::Mat& image, int row, Rgb c) {
  int n = 0;
  for (int col = 0; col < image.cols; ++col) n += is(image, col, row, c) ? 1 : 0;
  return n;
}

TEST(EgoGeometry, EarClippingCoversAConcavePolygonExactly) {
  const Polyline2 l_shape = {{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 3}, {0, 3}};
  double area = 0.0;
  for (const Triangle2& t : triangulate_polygon(l_shape)) {
    const double a = 0.5 * ((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x());
    EXPECT_GT(a, 0.0);
    area += a;
  }
  EXPECT_NEAR(area, 6.0, 1e-12);
  EXPECT_EQ(triangulate_polygon(l_shape).size(), 4u);
}

double signed_area(const Triangle2& t) {
  return 0.5 * ((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x());
}

TEST(EgoGeometry, SubdivisionIsConformingAndKeepsArea) {
  const Triangle2 t = {Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 0), Eigen::Vector2d(0, 4)};
  const auto parts = subdivide(t, 1.5);
  // n = ceil(sqrt(116) / 1.5) = 8 grid; edges split 7 (10 m), 3 (4 m) and 8 (10.77 m) times.
  EXPECT_LE(parts.size(), 64u);
  double area = 0.0;
  for (const Triangle2& s : parts) {
    EXPECT_GT(signed_area(s), 0.0);  // no fold-over from snapping
    area += signed_area(s);
  }
  EXPECT_NEAR(area, 20.0, 1e-9);
  // The edge (0,0)-(10,0) carries exactly its own 7 split points, whatever the other edges.
  std::set<double> on_edge;
  for (const Triangle2& s : parts)
    for (const auto& p : s)
      if (p.y() == 0.0) on_edge.insert(p.x());
  ASSERT_EQ(on_edge.size(), 8u);
  int k = 0;
  for (double x : on_edge) EXPECT_DOUBLE_EQ(x, 10.0 * k++ / 7.0);
  // A neighbour across that edge (reversed) gets bit-identical points.
  const Triangle2 below = {Eigen::Vector2d(10, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(5, -1)};
  std::set<double> below_edge;
  for (const Triangle2& s : subdivide(below, 1.5))
    for (const auto& p : s)
      if (p.y() == 0.0) below_edge.insert(p.x());
  EXPECT_EQ(below_edge, on_edge);
}

TEST(TriangleRaster, NearPlaneClipKeepsOnlyTheFrontPart) {
  const CameraTriangle t = {Eigen::Vector3d(0, 1, -2), Eigen::Vector3d(1, 1, 4), Eigen::Vector3d(-1, 1, 4)};
  const auto poly = clip_to_near_plane(t, 0.5);
  ASSERT_EQ(poly.size(), 4u);
  for (const auto& p : poly) EXPECT_GE(p.z(), 0.5);
  EXPECT_EQ(clip_to_near_plane(
                {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, -1), Eigen::Vector3d(0, 1, -1)}, 0.5)
                .size(),
            0u);
}

TEST(EgoViewRenderer, StraightLineProjectsWhereThePinholeFormulaSays) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);  // cx = 200, cy = 150
  LocalMap local;
  LocalLane lane = straight_lane(1, 5.1, 24.9, 1.0, -2.0, LaneMarkType::None, LaneMarkType::SolidWhite);
  lane.render_left = false;
  local.lanes.push_back(lane);
  local.reindex();
  EgoViewOptions options;
  options.boundary_samples = 2;
  const cv::Mat image = EgoViewRenderer(options).render(local, {camera, SE3(), nullptr, nullptr});
  // Ground point (x, y, 0): z_cam = x, u = 200 - 200 y / x, v = 150 + 300 / x.
  int top = image.rows, bottom = -1;
  for (int row = 0; row < image.rows; ++row) {
    double sum = 0.0;
    int n = 0;
    for (int col = 0; col < image.cols; ++col)
      if (is(image, col, row, ego_colour::kWhite)) sum += col, ++n;
    if (n == 0) continue;
    top = std::min(top, row);
    bottom = std::max(bottom, row);
    const double x = 300.0 / (row - 150.0);  // the ground depth of this row's pixel centres
    EXPECT_NEAR(sum / n, 200.0 + 400.0 / x, 0.75) << "row " << row;
  }
  // Ends: v(24.9) = 162.05 -> first covered row 163; v(5.1) = 208.82 -> last covered row 208.
  EXPECT_EQ(top, 163);
  EXPECT_EQ(bottom, 208);
  // The lane polygon fills between the boundaries: at row 180 (x = 10) from u = 180 to u = 240.
  EXPECT_TRUE(is(image, 190, 180, ego_colour::kLanePolygon));
  EXPECT_TRUE(is(image, 175, 180, Rgb{0, 0, 0}));
}

TEST(EgoViewRenderer, PolygonCrossingTheNearPlaneLeavesTheSkyBlack) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);
  LocalMap local;
  local.drivable_areas.push_back(square_area(50.0));  // extends 50 m behind the camera
  const cv::Mat image = EgoViewRenderer().render(local, {camera, SE3(), nullptr, nullptr});
  for (int row = 0; row <= 150; ++row) EXPECT_EQ(count_in_row(image, row, Rgb{0, 0, 0}), image.cols) << row;
  // Far edge x = 50 at v = 156: rows 157.. are ground inside the square over the full width.
  for (int row = 157; row < image.rows; ++row)
    EXPECT_EQ(count_in_row(image, row, ego_colour::kDrivableArea), image.cols) << row;
}

/// Ground returns from 2 m to 10 m, and a wall at x = 10 m up to 5 m high.
std::vector<Eigen::Vector3f> ground_and_wall() {
  std::vector<Eigen::Vector3f> points;
  for (double y = -20.0; y <= 20.0; y += 0.05) {
    for (double x = 2.0; x < 10.0; x += 0.05) points.emplace_back(x, y, 0.0f);
    for (double z = 0.0; z <= 5.0; z += 0.05) points.emplace_back(10.0f, y, z);
  }
  return points;
}

TEST(DepthMap, SplatsAndFillsInsideTheHullOnly) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);
  const DepthMap depth = DepthMap::from_sweep(ground_and_wall(), SE3(), camera);
  EXPECT_GT(depth.projected_points(), 0);
  EXPECT_NEAR(depth.at(200, 170), 10.0, 1e-3);           // the wall
  EXPECT_NEAR(depth.at(200, 250), 300.0 / 100.0, 0.05);  // ground at x = 3 m
  EXPECT_TRUE(std::isnan(depth.at(200, 5)));             // above the wall: no support
}

TEST(EgoViewRenderer, DepthTestHidesTheGroundBehindAWall) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);
  const DepthMap depth = DepthMap::from_sweep(ground_and_wall(), SE3(), camera);
  LocalMap local;
  local.drivable_areas.push_back(square_area(50.0));
  const cv::Mat image = EgoViewRenderer().render(local, {camera, SE3(), nullptr, &depth});
  // Before the wall (x < 10 m, rows > 180, down to the lowest return at x = 2.05 m, row 296): drawn. Behind
  // it (x = 12..50 m, rows 156..175): hidden.
  for (int row = 185; row <= 296; ++row) EXPECT_TRUE(is(image, 200, row, ego_colour::kDrivableArea)) << row;
  for (int row = 157; row < 175; ++row) EXPECT_TRUE(is(image, 200, row, Rgb{0, 0, 0})) << row;
  // Below the lowest return there is no support: not drawn (the reference rule).
  EXPECT_TRUE(is(image, 200, 299, Rgb{0, 0, 0}));
  // Without the depth map the same rows are drawn.
  const cv::Mat open = EgoViewRenderer().render(local, {camera, SE3(), nullptr, nullptr});
  EXPECT_TRUE(is(open, 200, 165, ego_colour::kDrivableArea));
}

TEST(EgoViewRenderer, LineWidthsShrinkWithDistance) {
  const PinholeCamera camera = forward_camera(801, 601, 800.0);  // cx = 400, cy = 300
  LocalMap local;
  LocalLane lane = straight_lane(1, 3.0, 40.0, 3.0, 0.0, LaneMarkType::None, LaneMarkType::SolidWhite);
  lane.render_left = false;
  local.lanes.push_back(lane);
  local.reindex();
  const cv::Mat image = EgoViewRenderer().render(local, {camera, SE3(), nullptr, nullptr});
  // v = 300 + 1200 / x: x = 10 m -> row 420, x = 20 m -> row 360. Width = 800 * 0.15 / x.
  const int at10 = count_in_row(image, 420, ego_colour::kWhite),
            at20 = count_in_row(image, 360, ego_colour::kWhite);
  EXPECT_NEAR(at10, 12, 1);
  EXPECT_NEAR(at20, 6, 1);
  EXPECT_NEAR(static_cast<double>(at10) / at20, 2.0, 0.35);
}

TEST(EgoViewRenderer, DashedAndDoubleLinesAreBuiltInMetres) {
  const PinholeCamera camera = forward_camera(801, 601, 800.0);
  LocalMap local;
  LocalLane lane = straight_lane(1, 0.0, 40.0, 3.0, 0.0, LaneMarkType::None, LaneMarkType::DoubleSolidYellow);
  lane.render_left = false;
  local.lanes.push_back(lane);
  local.reindex();
  const cv::Mat image = EgoViewRenderer().render(local, {camera, SE3(), nullptr, nullptr});
  // At x = 10 m (row 420) two yellow runs, centres at u = 400 -/+ 800 * 0.19 / 10 = 384.8, 415.2.
  std::vector<int> cols;
  for (int col = 0; col < image.cols; ++col)
    if (is(image, col, 420, ego_colour::kYellow)) cols.push_back(col);
  ASSERT_FALSE(cols.empty());
  EXPECT_NEAR(cols.front(), 384.8 - 6, 1.0);
  EXPECT_NEAR(cols.back(), 415.2 + 6, 1.0);
  EXPECT_TRUE(is(image, 400, 420, ego_colour::kLanePolygon) || is(image, 400, 420, Rgb{0, 0, 0}));
}

TEST(ChangeGate, NeedsAProjectedAndUnoccludedSample) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);
  const DepthMap depth = DepthMap::from_sweep(ground_and_wall(), SE3(), camera);
  const EgoViewOptions options;
  const EgoViewScene scene{camera, SE3(), nullptr, &depth};
  const Polyline3 ahead = {{4, -1, 0}, {8, -1, 0}}, behind_wall = {{15, -1, 0}, {25, -1, 0}},
                  behind_car = {{-10, 0, 0}, {-3, 0, 0}};
  EXPECT_TRUE(sample_visibility({ahead}, scene, options).visible);
  const GateResult hidden = sample_visibility({behind_wall}, scene, options);
  EXPECT_GT(hidden.in_image, 0);
  EXPECT_EQ(hidden.unoccluded, 0);
  EXPECT_FALSE(hidden.visible);
  EXPECT_EQ(sample_visibility({behind_car}, scene, options).in_image, 0);
  EgoViewOptions reference = options;
  reference.gate_occlusion = false;
  EXPECT_TRUE(sample_visibility({behind_wall}, scene, reference).visible);
}

TEST(EgoViewRenderer, OutputIsIdenticalForOneAndTwoThreads) {
  const PinholeCamera camera = forward_camera(401, 301, 200.0);
  const DepthMap depth = DepthMap::from_sweep(ground_and_wall(), SE3(), camera);
  LocalMap local;
  local.drivable_areas.push_back(square_area(50.0));
  local.lanes.push_back(
      straight_lane(1, 0.0, 40.0, 1.5, -1.5, LaneMarkType::DashedWhite, LaneMarkType::SolidYellow));
  local.reindex();
  auto render_all = [&](int threads) {
    std::vector<cv::Mat> images(6);
    oneapi::tbb::task_arena arena(threads);
    arena.execute([&] {
      oneapi::tbb::parallel_for(0, 6, [&](int i) {
        const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5 * i, 0.1 * i, 0));
        images[i] = EgoViewRenderer().render(local, {camera, pose, nullptr, &depth});
      });
    });
    return images;
  };
  const auto one = render_all(1), two = render_all(2);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(cv::norm(one[i], two[i], cv::NORM_INF), 0.0) << i;
}

}  // namespace
}  // namespace tbv
