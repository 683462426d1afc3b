// The procedural town's lane graph and the analytic world texture.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <set>

#include "sim/ground_surface.h"
#include "sim/procedural_town.h"
#include "sim/world_texture.h"

namespace tbv::sim {
namespace {

class TownTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { town_ = new Town(build_procedural_town(TownParams{}, 3)); }
  static void TearDownTestSuite() { delete town_; }
  static Town* town_;
};
Town* TownTest::town_ = nullptr;

TEST_F(TownTest, LaneGraphIsConsistent) {
  const VectorMap& map = town_->map;
  ASSERT_GT(map.lane_segments.size(), 60u);
  std::set<LaneMarkType> marks;
  int bikes = 0, intersection = 0;
  for (const auto& lane : map.lane_segments) {
    marks.insert(lane.left_mark);
    marks.insert(lane.right_mark);
    bikes += lane.lane_type == LaneType::Bike;
    intersection += lane.is_intersection;
    for (auto s : lane.successors) {
      const LaneSegment* next = map.find_lane(s);
      ASSERT_NE(next, nullptr) << lane.id;
      EXPECT_NE(std::find(next->predecessors.begin(), next->predecessors.end(), lane.id),
                next->predecessors.end());
      EXPECT_LT((lane.right_boundary.back() - next->right_boundary.front()).norm(), 1e-9);
      EXPECT_LT((lane.left_boundary.back() - next->left_boundary.front()).norm(), 1e-9);
    }
    if (lane.right_neighbor) {
      const LaneSegment* r = map.find_lane(*lane.right_neighbor);
      ASSERT_NE(r, nullptr);
      EXPECT_EQ(r->left_neighbor, lane.id);
      EXPECT_LT((lane.right_boundary.front() - r->left_boundary.front()).norm(), 1e-9);
    }
    if (lane.left_neighbor && !lane.is_intersection) {
      const LaneSegment* l = map.find_lane(*lane.left_neighbor);
      ASSERT_NE(l, nullptr);
      // Same direction: l's right neighbour is this lane; opposite: both name each other as left.
      EXPECT_TRUE(l->right_neighbor == lane.id || l->left_neighbor == lane.id) << lane.id;
    }
    // Left boundary to the left of the direction of travel.
    const Eigen::Vector2d d = (lane.right_boundary.back() - lane.right_boundary.front()).head<2>();
    const Eigen::Vector2d off = (lane.left_boundary.front() - lane.right_boundary.front()).head<2>();
    EXPECT_GT(d.x() * off.y() - d.y() * off.x(), 0) << lane.id;
  }
  EXPECT_GT(bikes, 0);
  EXPECT_GT(intersection, 10);
  for (auto m : {LaneMarkType::DoubleSolidYellow, LaneMarkType::DashedWhite, LaneMarkType::SolidWhite,
                 LaneMarkType::None})
    EXPECT_TRUE(marks.count(m)) << to_string(m);
  EXPECT_EQ(map.pedestrian_crossings.size(), 4u);
  EXPECT_EQ(map.drivable_areas.size(), 5u);
  for (const auto& lane : map.lane_segments)
    for (const auto& p : lane.left_boundary) {
      EXPECT_GT(p.x(), 990);
      EXPECT_LT(p.x(), 1410);
      EXPECT_GT(p.y(), 1990);
      EXPECT_LT(p.y(), 2410);
    }
  EXPECT_GE(town_->routes.size(), 8u);
}

TEST_F(TownTest, GroundIsSlopedAndCrowned) {
  const AnalyticGround g(town_->ground);
  double lo = 1e9, hi = -1e9;
  for (double x = 1010; x <= 1390; x += 20)
    for (double y = 2010; y <= 2390; y += 20) {
      lo = std::min(lo, g.height(x, y));
      hi = std::max(hi, g.height(x, y));
    }
  EXPECT_GT(hi - lo, 2.0);
  EXPECT_LT(hi - lo, 10.0);
  // Crown: relative to the same ground without crown, the axis is 6 cm higher than the kerb.
  AnalyticGroundParams flat = town_->ground;
  flat.crown_height_m = 0;
  const AnalyticGround g0(flat);
  const double axis = g.height(1300, 2200) - g0.height(1300, 2200);
  const double kerb = g.height(1300, 2207) - g0.height(1300, 2207);
  EXPECT_NEAR(axis - kerb, 0.12 * (1 - std::exp(-(7.0 / 8.0) * (7.0 / 8.0))), 1e-6);
}

TEST_F(TownTest, TexturePaintsTheMapAndNothingWhereItSaysNone) {
  TextureParams tp;
  tp.seed = 11;
  std::vector<Polyline2> rings;
  for (const auto& d : town_->map.drivable_areas) rings.push_back(to_xy(d.boundary));
  const WorldTexture tex(tp, rings, paint_from_map(town_->map, tp));
  // East arm: centreline y = 2200 (double yellow at +-0.15 m), lane line y = 2196.5 (dashed,
  // 3 m paint from each segment start), outer edge y = 2193 (solid white). Entry at x = 1211.4.
  const double x_entry = 1200 + 6.9 + 4.5;
  auto is_white = [&](double x, double y) { return tex.color_at(x, y).minCoeff() > 220; };
  auto is_asphalt = [&](double x, double y) {
    const Rgb c = tex.color_at(x, y);
    return c.maxCoeff() < 110 && c.minCoeff() > 55;
  };
  EXPECT_GT(tex.color_at(1250, 2200.15).x(), 200);  // yellow: red high, blue low
  EXPECT_LT(tex.color_at(1250, 2200.15).z(), 80);
  EXPECT_TRUE(is_asphalt(1250, 2200.0));           // the gap between the two yellow lines
  EXPECT_TRUE(is_white(x_entry + 1.5, 2196.5));    // dash centre
  EXPECT_TRUE(is_asphalt(x_entry + 7.5, 2196.5));  // dash gap
  EXPECT_TRUE(is_white(1300, 2193.0));             // solid edge line
  EXPECT_TRUE(is_asphalt(1100, 2193.02));          // west arm outer edge: NONE, no paint
  EXPECT_EQ(tex.paint_coverage(1100, 2193.0), 0.0);
  // Crosswalk on the east arm: s 0.5..3.5 m from the box edge, bars 0.5 m along y.
  const double xc = 1200 + 6.9 + 2.0;
  int bars = 0;
  int gaps = 0;
  for (int j = 0; j < 27; ++j) {
    const double y = 2193.5 + 0.5 * j;  // bar centres (even j) and gap centres (odd j)
    bars += is_white(xc, y);
    gaps += is_asphalt(xc, y);
    if (!is_white(xc, y) && !is_asphalt(xc, y)) ADD_FAILURE() << y << ": " << tex.color_at(xc, y).transpose();
  }
  EXPECT_EQ(bars, 14);
  EXPECT_EQ(gaps, 13);
  EXPECT_TRUE(is_white(1200 + 6.9 + 4.5, 2203.0));  // stop line on the inbound side
  // Outside: kerb, sidewalk, grass.
  EXPECT_GT(tex.drivable_signed_distance(1300, 2208.5), 1.4);
  EXPECT_NEAR(tex.color_at(1300, 2209.0).x(), tp.sidewalk.x(), 10);
  EXPECT_NEAR(tex.color_at(1300, 2220.0).y(), tp.grass.y(), 25);
  EXPECT_LT(tex.drivable_signed_distance(1300, 2200), -6.9);
}

TEST_F(TownTest, TextureRoundTripsThroughJson) {
  TextureParams tp;
  tp.seed = 99;
  std::vector<Polyline2> rings;
  for (const auto& d : town_->map.drivable_areas) rings.push_back(to_xy(d.boundary));
  const WorldTexture a(tp, rings, paint_from_map(town_->map, tp));
  const WorldTexture b = WorldTexture::from_json(nlohmann::json::parse(a.to_json().dump()));
  for (int i = 0; i < 500; ++i) {
    const double x = 1180 + (i % 25) * 1.37, y = 2180 + (i / 25) * 2.11;
    EXPECT_EQ(a.color_at(x, y, 0.01), b.color_at(x, y, 0.01));
  }
  AnalyticGroundParams g2 = nlohmann::json(town_->ground).get<AnalyticGroundParams>();
  EXPECT_EQ(AnalyticGround(g2).height(1234.5, 2210.25),
            AnalyticGround(town_->ground).height(1234.5, 2210.25));
}

}  // namespace
}  // namespace tbv::sim
