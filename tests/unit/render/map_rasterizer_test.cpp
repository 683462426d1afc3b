#include "render/map_rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/config.h"
#include "core/error.h"

namespace tbv {
namespace {

// A canvas centred exactly on a lattice point: pixel (col, row) is at
// x = 1000 + (col - 1000) * 0.02, y = 2000 - (row - 1000) * 0.02.
const Eigen::Vector2d kCentre(1000.0, 2000.0);
constexpr double kRes = 0.02;

double row_of(double y) {
  return 1000.0 - (y - kCentre.y()) / kRes;
}
int col_of(double x) {
  return static_cast<int>(std::lround(1000.0 + (x - kCentre.x()) / kRes));
}

cv::Vec3b at_city(const cv::Mat& image, const BevCanvas& canvas, double x, double y) {
  const cv::Point p = BevCanvas::pixel_index(canvas.city_to_pixel({x, y}));
  return image.at<cv::Vec3b>(p);
}

cv::Vec3b rgb(Rgb c) {
  return {c.r, c.g, c.b};
}

Polyline3 horizontal(double y, double x0, double x1) {
  return {{x0, y, 0.0}, {x1, y, 0.0}};
}

LaneSegment lane(std::int64_t id, double y_right, double y_left, double x0, double x1,
                 LaneMarkType right_mark, LaneMarkType left_mark) {
  LaneSegment l;
  l.id = id;
  l.right_boundary = horizontal(y_right, x0, x1);
  l.left_boundary = horizontal(y_left, x0, x1);
  l.right_mark = right_mark;
  l.left_mark = left_mark;
  return l;
}

// A painter for one draw call (tests only; real code keeps one painter per image).
// A painter for one drawing call: *painter_of(image, canvas) lives to the end of the statement.
// (Not a static: a painter outliving the test would be destroyed after the thread's spare
// coverage raster at exit.)
std::unique_ptr<BevPainter> painter_of(cv::Mat& image, const BevCanvas& canvas) {
  return std::make_unique<BevPainter>(image, canvas);
}

cv::Mat black(const BevCanvas& canvas) {
  return cv::Mat(canvas.cv_size(), CV_8UC3, cv::Scalar::all(0));
}

// The red channel down one column between two rows.
std::vector<double> column_profile(const cv::Mat& image, int col, int row0, int row1) {
  std::vector<double> values;
  for (int r = row0; r <= row1; ++r) values.push_back(image.at<cv::Vec3b>(r, col)[0]);
  return values;
}

struct LineMeasure {
  double width = 0.0;   // coverage-weighted width in px
  double centre = 0.0;  // coverage-weighted row
};

LineMeasure measure(const std::vector<double>& profile, int row0) {
  LineMeasure m;
  double sum = 0.0;
  for (std::size_t i = 0; i < profile.size(); ++i) {
    sum += profile[i];
    m.centre += profile[i] * static_cast<double>(row0 + static_cast<int>(i));
  }
  m.width = sum / 255.0;
  m.centre /= sum;
  return m;
}

// Fraction of pixels along a row (between two columns) whose red channel exceeds 127, and the
// number of separate runs of them.
std::pair<double, int> duty_and_runs(const cv::Mat& image, int row, int col0, int col1) {
  int on = 0, runs = 0;
  bool prev = false;
  for (int c = col0; c <= col1; ++c) {
    const bool lit = image.at<cv::Vec3b>(row, c)[0] > 127;
    on += lit ? 1 : 0;
    runs += (lit && !prev) ? 1 : 0;
    prev = lit;
  }
  return {static_cast<double>(on) / (col1 - col0 + 1), runs};
}

TEST(MapRasterizer, SolidWhiteLineIsSixPixelsWideAtItsRow) {
  const BevCanvas canvas(kCentre);
  const MapRasterizer rasterizer;
  cv::Mat image = black(canvas);
  ASSERT_EQ(rasterizer.draw_boundary(*painter_of(image, canvas), horizontal(2000.5, 985, 1015),
                                     LaneMarkType::SolidWhite, BoundarySide::Right),
            1);
  ASSERT_DOUBLE_EQ(row_of(2000.5), 975.0);
  const auto profile = column_profile(image, 1000, 960, 990);
  const LineMeasure m = measure(profile, 960);
  EXPECT_NEAR(m.width, 6.0, 0.5);
  EXPECT_NEAR(m.centre, 975.0, 0.1);
  for (int r = 974; r <= 976; ++r) EXPECT_EQ(image.at<cv::Vec3b>(r, 1000), cv::Vec3b(255, 255, 255)) << r;
  EXPECT_EQ(image.at<cv::Vec3b>(968, 1000), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(image.at<cv::Vec3b>(982, 1000), cv::Vec3b(0, 0, 0));
}

TEST(MapRasterizer, LinesAreSubPixelAccurateAndAntiAliased) {
  const BevCanvas canvas(kCentre);
  const MapRasterizer rasterizer;
  for (const double frac : {0.25, 0.5, 0.8}) {
    cv::Mat image = black(canvas);
    const double y = 2000.5 - frac * kRes;  // row 975 + frac
    rasterizer.draw_boundary(*painter_of(image, canvas), horizontal(y, 985, 1015), LaneMarkType::SolidWhite,
                             BoundarySide::Left);
    const auto profile = column_profile(image, 1000, 960, 990);
    const LineMeasure m = measure(profile, 960);
    EXPECT_NEAR(m.centre, 975.0 + frac, 0.15) << frac;
    EXPECT_NEAR(m.width, 6.0, 0.5) << frac;
    // Edges blend unless they fall exactly on pixel borders (frac 0.5: 972.5 and 978.5).
    const bool has_partial =
        std::any_of(profile.begin(), profile.end(), [](double v) { return v > 0.0 && v < 255.0; });
    EXPECT_EQ(has_partial, frac != 0.5) << frac;
    if (frac == 0.25) {  // edges at 972.25 and 978.25: exact area coverage 0.25 and 0.75
      EXPECT_NEAR(image.at<cv::Vec3b>(972, 1000)[0], 0.25 * 255, 1.0);
      EXPECT_NEAR(image.at<cv::Vec3b>(978, 1000)[0], 0.75 * 255, 1.0);
    }
  }
}

TEST(MapRasterizer, DashedLineIsHalfOnOverItsLength) {
  const BevCanvas canvas(kCentre);
  cv::Mat image = black(canvas);
  MapRasterizer().draw_boundary(*painter_of(image, canvas), horizontal(2000.5, 985, 1015),
                                LaneMarkType::DashedWhite, BoundarySide::Right);
  // 30 m: 30 pieces of 1 m, 15 dashes; the painted length of each (caps included) is 1 m.
  const auto [duty, runs] = duty_and_runs(image, 975, col_of(985), col_of(1015));
  EXPECT_NEAR(duty, 0.5, 0.05);
  EXPECT_EQ(runs, 15);
  // The first dash starts at the lane-segment start, the phase restarts per segment.
  EXPECT_EQ(image.at<cv::Vec3b>(975, col_of(985.3))[0], 255);
  EXPECT_EQ(image.at<cv::Vec3b>(975, col_of(986.5))[0], 0);
  EXPECT_EQ(image.at<cv::Vec3b>(975, col_of(987.5))[0], 255);
}

TEST(MapRasterizer, DoubleLinesAreTwelvePixelsAtPlusMinusSevenPointSix) {
  const BevCanvas canvas(kCentre);
  cv::Mat image = black(canvas);
  MapRasterizer().draw_boundary(*painter_of(image, canvas), horizontal(2000.5, 985, 1015),
                                LaneMarkType::DoubleSolidYellow, BoundarySide::Right);
  const LineMeasure upper = measure(column_profile(image, 1000, 950, 974), 950);
  const LineMeasure lower = measure(column_profile(image, 1000, 976, 1000), 976);
  EXPECT_NEAR(upper.centre, 975.0 - 7.6, 0.2);
  EXPECT_NEAR(lower.centre, 975.0 + 7.6, 0.2);
  EXPECT_NEAR(upper.width, 12.0, 0.6);
  EXPECT_NEAR(lower.width, 12.0, 0.6);
  EXPECT_NEAR(lower.centre - upper.centre, 15.2, 0.3);
  // About 3 px of gap between them: the boundary row itself stays dark.
  EXPECT_LT(image.at<cv::Vec3b>(975, 1000)[0], 40);
  EXPECT_EQ(image.at<cv::Vec3b>(967, 1000), rgb(bev_colour::kYellow));
  EXPECT_EQ(image.at<cv::Vec3b>(983, 1000), rgb(bev_colour::kYellow));
}

TEST(MapRasterizer, SolidDashPutsTheSolidLineOnTheLaneSide) {
  const BevCanvas canvas(kCentre);
  const int c0 = col_of(986), c1 = col_of(1014);
  // On a right boundary heading +x the lane is to the left (up in the image, row 967).
  cv::Mat right = black(canvas);
  MapRasterizer().draw_boundary(*painter_of(right, canvas), horizontal(2000.5, 985, 1015),
                                LaneMarkType::SolidDashWhite, BoundarySide::Right);
  EXPECT_NEAR(duty_and_runs(right, 967, c0, c1).first, 1.0, 1e-9);
  EXPECT_NEAR(duty_and_runs(right, 983, c0, c1).first, 0.5, 0.05);
  // On a left boundary the lane is to the right (down, row 983).
  cv::Mat left = black(canvas);
  MapRasterizer().draw_boundary(*painter_of(left, canvas), horizontal(2000.5, 985, 1015),
                                LaneMarkType::SolidDashWhite, BoundarySide::Left);
  EXPECT_NEAR(duty_and_runs(left, 983, c0, c1).first, 1.0, 1e-9);
  EXPECT_NEAR(duty_and_runs(left, 967, c0, c1).first, 0.5, 0.05);
  // DASH_SOLID_WHITE is drawn (mirror of SOLID_DASH_WHITE), not rejected.
  cv::Mat mirrored = black(canvas);
  MapRasterizer().draw_boundary(*painter_of(mirrored, canvas), horizontal(2000.5, 985, 1015),
                                LaneMarkType::DashSolidWhite, BoundarySide::Right);
  EXPECT_NEAR(duty_and_runs(mirrored, 983, c0, c1).first, 1.0, 1e-9);
  EXPECT_NEAR(duty_and_runs(mirrored, 967, c0, c1).first, 0.5, 0.05);
}

TEST(MapRasterizer, CrosswalkStripesMatchItsLengthGrayFirst) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  PedestrianCrossing crossing;
  crossing.id = 7;
  crossing.edge1 = {Eigen::Vector3d(990, 1997, 0), Eigen::Vector3d(994, 1997, 0)};  // 4 m: A, v0 at x = 990
  crossing.edge2 = {Eigen::Vector3d(989, 2000, 0), Eigen::Vector3d(995, 2000, 0)};
  map.pedestrian_crossings.push_back(crossing);
  RasterStats stats;
  const cv::Mat image = MapRasterizer().render(map, canvas, {}, &stats);
  EXPECT_EQ(stats.crosswalks, 1);
  // ceil(2 * 4) - 1 = 7 stripes of 4/7 m, alternating, gray at the v0 end.
  const int row = static_cast<int>(row_of(1998.5));
  std::vector<cv::Vec3b> runs;
  int run_length = 0;
  for (int c = col_of(990) + 1; c < col_of(994); ++c) {
    const cv::Vec3b v = image.at<cv::Vec3b>(row, c);
    const bool pure = v == rgb(bev_colour::kCrosswalkGray) || v == rgb(bev_colour::kCrosswalkWhite);
    if (!pure) continue;
    if (runs.empty() || runs.back() != v) {
      runs.push_back(v);
      run_length = 0;
    }
    ++run_length;
  }
  ASSERT_EQ(runs.size(), 7u);
  for (std::size_t i = 0; i < runs.size(); ++i)
    EXPECT_EQ(runs[i], rgb(i % 2 == 0 ? bev_colour::kCrosswalkGray : bev_colour::kCrosswalkWhite)) << i;
  // Outside the rectangle (y < 1997, or x beyond 994 where only edge2 reaches): background.
  EXPECT_EQ(at_city(image, canvas, 992, 1996.9), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(at_city(image, canvas, 994.5, 1999), cv::Vec3b(0, 0, 0));
}

TEST(MapRasterizer, UnfittableCrosswalkIsSkippedNotFatal) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  PedestrianCrossing crossing;
  crossing.edge1 = {Eigen::Vector3d(990, 1997, 0), Eigen::Vector3d(990, 1997, 0)};
  crossing.edge2 = {Eigen::Vector3d(989, 2000, 0), Eigen::Vector3d(995, 2000, 0)};
  map.pedestrian_crossings.push_back(crossing);
  RasterStats stats;
  const cv::Mat image = MapRasterizer().render(map, canvas, {}, &stats);
  EXPECT_EQ(stats.crosswalks_unfit, 1);
  EXPECT_EQ(cv::countNonZero(image.reshape(1)), 0);
}

TEST(MapRasterizer, EntitiesOutsideTheWindowLeaveTheCanvasUntouched) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  // East of the window (x > 1020.01) by more than a stroke half-width (the 25 px stop line
  // reaches 0.25 m west of x = 1021), all layers.
  LaneSegment east =
      lane(1, 2000.0, 2003.5, 1021.0, 1050.0, LaneMarkType::DoubleSolidYellow, LaneMarkType::SolidWhite);
  east.is_intersection = true;
  map.lane_segments.push_back(east);
  map.lane_segments.push_back(
      lane(2, 1900.0, 1903.5, 900.0, 1100.0, LaneMarkType::SolidWhite, LaneMarkType::DashedWhite));
  DrivableArea area;
  area.boundary = {{1021, 1990, 0}, {1030, 1990, 0}, {1030, 2010, 0}, {1021, 2010, 0}};
  map.drivable_areas.push_back(area);
  PedestrianCrossing crossing;
  crossing.edge1 = {Eigen::Vector3d(1025, 1997, 0), Eigen::Vector3d(1029, 1997, 0)};
  crossing.edge2 = {Eigen::Vector3d(1025, 2000, 0), Eigen::Vector3d(1029, 2000, 0)};
  map.pedestrian_crossings.push_back(crossing);
  RasterStats stats;
  const cv::Mat image = MapRasterizer().render(map, canvas, {}, &stats);
  EXPECT_EQ(cv::countNonZero(image.reshape(1)), 0);
  EXPECT_EQ(stats.drivable_areas + stats.lane_polygons + stats.boundary_strokes + stats.stop_lines +
                stats.crosswalks,
            0);
}

TEST(MapRasterizer, HugeCoordinatesAreClippedNotOverflowed) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  DrivableArea area;  // covers the whole window, corners far beyond int fixed point
  area.boundary = {{-1e12, -1e12, 0}, {1e12, -1e12, 0}, {1e12, 1e12, 0}, {-1e12, 1e12, 0}};
  map.drivable_areas.push_back(area);
  LaneSegment far = lane(3, 2000.5, 1e9, -1e9, 1e9, LaneMarkType::SolidWhite, LaneMarkType::None);
  map.lane_segments.push_back(far);
  RenderFlags flags{{3, LaneRenderFlags{false, true}}};
  const cv::Mat image = MapRasterizer().render(map, canvas, flags);
  EXPECT_EQ(image.at<cv::Vec3b>(1990, 5), rgb(bev_colour::kDrivableArea));
  EXPECT_EQ(image.at<cv::Vec3b>(2000, 2000), rgb(bev_colour::kDrivableArea));
  EXPECT_EQ(image.at<cv::Vec3b>(975, 1000), rgb(bev_colour::kWhite));
  EXPECT_EQ(image.at<cv::Vec3b>(500, 1000), rgb(bev_colour::kLanePolygon));
}

TEST(MapRasterizer, LayersStackBackToFront) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  DrivableArea area;
  area.boundary = {{985, 1985, 0}, {1015, 1985, 0}, {1015, 2015, 0}, {985, 2015, 0}};
  map.drivable_areas.push_back(area);
  LaneSegment l = lane(10, 1998.0, 2002.0, 990.0, 1010.0, LaneMarkType::SolidWhite, LaneMarkType::None);
  l.is_intersection = true;
  map.lane_segments.push_back(l);
  PedestrianCrossing crossing;  // across the lane: walking axis along y, stripes stacked in y
  crossing.edge1 = {Eigen::Vector3d(1004, 1996, 0), Eigen::Vector3d(1004, 2004, 0)};
  crossing.edge2 = {Eigen::Vector3d(1006, 1996, 0), Eigen::Vector3d(1006, 2005, 0)};
  map.pedestrian_crossings.push_back(crossing);
  RasterStats stats;
  const cv::Mat image = MapRasterizer().render(map, canvas, {}, &stats);
  EXPECT_EQ(at_city(image, canvas, 987, 1990), rgb(bev_colour::kDrivableArea));
  EXPECT_EQ(at_city(image, canvas, 1000, 2000), rgb(bev_colour::kLanePolygon));
  EXPECT_EQ(at_city(image, canvas, 1000, 1998), rgb(bev_colour::kWhite));  // boundary over lane
  EXPECT_EQ(at_city(image, canvas, 1000, 2002), rgb(bev_colour::kRed));    // implicit boundary
  EXPECT_EQ(at_city(image, canvas, 980, 2000), cv::Vec3b(0, 0, 0));
  // Stop line: 25 px (0.5 m) white across the lane start at x = 990.
  EXPECT_EQ(at_city(image, canvas, 990.2, 2000), rgb(bev_colour::kStopLine));
  EXPECT_EQ(at_city(image, canvas, 989.8, 2000), rgb(bev_colour::kStopLine));
  EXPECT_EQ(at_city(image, canvas, 990.3, 2000), rgb(bev_colour::kLanePolygon));
  // Crosswalk over everything: stripe 0 (gray) at y = 1996..1996.53, stripe 11 (white) over the
  // red boundary at y = 2002.
  EXPECT_EQ(at_city(image, canvas, 1005, 1996.25), rgb(bev_colour::kCrosswalkGray));
  EXPECT_EQ(at_city(image, canvas, 1005, 2002), rgb(bev_colour::kCrosswalkWhite));
  EXPECT_EQ(stats.drivable_areas, 1);
  EXPECT_EQ(stats.lane_polygons, 1);
  EXPECT_EQ(stats.boundary_strokes, 2);
  EXPECT_EQ(stats.stop_lines, 1);
  EXPECT_EQ(stats.crosswalks, 1);

  MapRasterOptions no_stops;
  no_stops.draw_stop_lines = false;
  const cv::Mat plain = MapRasterizer(no_stops).render(map, canvas);
  EXPECT_EQ(at_city(plain, canvas, 990.2, 2000), rgb(bev_colour::kLanePolygon));
}

TEST(MapRasterizer, LaterLanesWinAndFlagsHideBoundaries) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  // Two lanes sharing the boundary y = 2000: lane 1's left copy (yellow), lane 2's right (white).
  map.lane_segments.push_back(
      lane(1, 1996.5, 2000.0, 990, 1010, LaneMarkType::SolidWhite, LaneMarkType::SolidYellow));
  map.lane_segments.push_back(
      lane(2, 2000.0, 2003.5, 990, 1010, LaneMarkType::SolidWhite, LaneMarkType::DashedWhite));
  const cv::Mat both = MapRasterizer().render(map, canvas);
  EXPECT_EQ(at_city(both, canvas, 1000, 2000), rgb(bev_colour::kWhite));
  const RenderFlags hide{{2, LaneRenderFlags{true, false}}, {1, LaneRenderFlags{false, true}}};
  const cv::Mat hidden = MapRasterizer().render(map, canvas, hide);
  EXPECT_EQ(at_city(hidden, canvas, 1000, 2000), rgb(bev_colour::kLanePolygon));
  EXPECT_EQ(at_city(hidden, canvas, 1000, 1996.5), rgb(bev_colour::kWhite));  // lane 1 right kept
}

TEST(MapRasterizer, EveryMarkTypeRendersInItsColour) {
  const BevCanvas canvas(kCentre);
  for (const LaneMarkType type : kAllLaneMarkTypes) {
    VectorMap map;
    map.lane_segments.push_back(lane(5, 2000.5, 2004.0, 985, 1015, type, LaneMarkType::None));
    const RenderFlags flags{{5, LaneRenderFlags{false, true}}};
    RasterStats stats;
    cv::Mat image;
    ASSERT_NO_THROW(image = MapRasterizer().render(map, canvas, flags, &stats)) << to_string(type);
    const cv::Vec3b expected = rgb(bev_mark_colour(type));
    const int col = col_of(985.5);  // inside the first dash of every dashed pattern
    if (is_double(type)) {
      EXPECT_EQ(stats.boundary_strokes, 2) << to_string(type);
      EXPECT_EQ(image.at<cv::Vec3b>(967, col), expected) << to_string(type);
      EXPECT_EQ(image.at<cv::Vec3b>(983, col), expected) << to_string(type);
    } else {
      EXPECT_EQ(stats.boundary_strokes, 1) << to_string(type);
      EXPECT_EQ(image.at<cv::Vec3b>(975, col), expected) << to_string(type);
    }
  }
}

TEST(MapRasterizer, HardEdgeModeUsesOnlyPaletteColours) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  map.lane_segments.push_back(
      lane(5, 2000.37, 2004.11, 985.3, 1015.7, LaneMarkType::DashedYellow, LaneMarkType::None));
  MapRasterOptions options;
  options.anti_alias = false;
  const cv::Mat image = MapRasterizer(options).render(map, canvas);
  for (int r = 700; r < 1000; ++r) {
    const cv::Vec3b v = image.at<cv::Vec3b>(r, 1000);
    EXPECT_TRUE(v == cv::Vec3b(0, 0, 0) || v == rgb(bev_colour::kLanePolygon) ||
                v == rgb(bev_colour::kYellow) || v == rgb(bev_colour::kRed))
        << r;
  }
}

TEST(MapRasterizer, RendersALocalMapWithItsFlags) {
  const BevCanvas canvas(kCentre);
  VectorMap map;
  map.lane_segments.push_back(
      lane(1, 1996.5, 2000.0, 990, 1010, LaneMarkType::SolidWhite, LaneMarkType::SolidYellow));
  map.reindex();
  LocalMap local = LocalMap::build(map, kCentre);
  ASSERT_EQ(local.lanes.size(), 1u);
  local.lanes[0].render_left = false;
  const cv::Mat image = MapRasterizer().render(local, canvas);
  EXPECT_EQ(at_city(image, canvas, 1000, 1999.96), rgb(bev_colour::kLanePolygon));  // inside a 6 px line
  EXPECT_EQ(at_city(image, canvas, 1000, 1996.5), rgb(bev_colour::kWhite));
}

TEST(MapRasterizer, RenderingIsDeterministic) {
  const BevCanvas canvas(kCentre + Eigen::Vector2d(0.3, -0.7));
  VectorMap map;
  map.lane_segments.push_back(
      lane(1, 1996.51, 2000.03, 990.1, 1010.9, LaneMarkType::DoubleDashWhite, LaneMarkType::SolidDashYellow));
  const cv::Mat a = MapRasterizer().render(map, canvas);
  const cv::Mat b = MapRasterizer().render(map, canvas);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(MapRasterizer, OptionsFromConfig) {
  const Config config = Config::from_yaml(
      "rasterize:\n  line_width_m: 0.2\n  draw_stop_lines: false\n  dash_length_m: 3.0\n", "test.yaml");
  const MapRasterOptions o = MapRasterOptions::from_config(config);
  EXPECT_DOUBLE_EQ(o.line_width_m, 0.2);
  EXPECT_FALSE(o.draw_stop_lines);
  EXPECT_DOUBLE_EQ(o.dash_length_m, 3.0);
  EXPECT_DOUBLE_EQ(o.double_line_offset_m, 0.152);  // default kept
  EXPECT_THROW(MapRasterOptions::from_config(Config::from_yaml("rasterize:\n  dash_gap_m: 0\n", "bad.yaml")),
               Error);
}

TEST(MapRasterizer, RejectsAWrongTargetImage) {
  const BevCanvas canvas(kCentre);
  cv::Mat small(100, 100, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(BevPainter(small, canvas), Error);
  cv::Mat wrong_type(2001, 2001, CV_32FC3);
  EXPECT_THROW(BevPainter(wrong_type, canvas), Error);
}

}  // namespace
}  // namespace tbv
