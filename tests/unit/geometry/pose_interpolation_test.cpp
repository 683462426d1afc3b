#include "geometry/pose_interpolation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"

namespace tbv {
namespace {

constexpr std::int64_t kT0 = 315966253572412942;  // a real log-clock value (> 2^53)

PoseRow yaw_row(std::int64_t t, double yaw, Eigen::Vector3d p) {
  return PoseRow{t, std::cos(yaw / 2), 0.0, 0.0, std::sin(yaw / 2), p.x(), p.y(), p.z()};
}

double yaw_of(const SE3& pose) {
  return std::atan2(pose.rotation()(1, 0), pose.rotation()(0, 0));
}

TEST(PoseTable, ExactLookupUsesIntegerEquality) {
  const std::vector<PoseRow> rows = {yaw_row(kT0, 0, {1, 2, 3}), yaw_row(kT0 + 1, 0.1, {4, 5, 6})};
  const PoseTable table = PoseTable::from_rows(rows, "poses.feather");
  ASSERT_TRUE(table.exact(kT0 + 1).has_value());
  EXPECT_DOUBLE_EQ(table.exact(kT0 + 1)->translation().x(), 4.0);
  EXPECT_FALSE(table.exact(kT0 + 2).has_value());
  EXPECT_FALSE(table.exact(kT0 - 1).has_value());
  const auto hit = table.lookup(kT0, 0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_FALSE(hit->interpolated);
}

TEST(PoseTable, InterpolatesHalfwayWithSlerpAndLinearTranslation) {
  const double quarter = std::numbers::pi / 2;
  const std::vector<PoseRow> rows = {yaw_row(kT0, 0.0, {0, 0, 0}),
                                     yaw_row(kT0 + 10'000'000, quarter, {2, 4, -6})};
  const PoseTable table = PoseTable::from_rows(rows, "poses.feather");
  const auto mid = table.lookup(kT0 + 5'000'000, 10'000'000);
  ASSERT_TRUE(mid.has_value());
  EXPECT_TRUE(mid->interpolated);
  EXPECT_EQ(mid->gap_ns, 10'000'000);
  EXPECT_NEAR(yaw_of(mid->pose), quarter / 2, 1e-12);
  EXPECT_NEAR((mid->pose.translation() - Eigen::Vector3d(1, 2, -3)).norm(), 0.0, 1e-12);
  // A quarter of the way, 1 ns resolution on a clock beyond 2^53.
  const auto q = table.lookup(kT0 + 2'500'000, 10'000'000);
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(yaw_of(q->pose), quarter / 4, 1e-12);
}

TEST(PoseTable, SlerpTakesTheShortArcWhateverTheQuaternionSign) {
  const double yaw = 0.4;
  PoseRow b = yaw_row(kT0 + 100, yaw, {0, 0, 0});
  b.qw = -b.qw;  // -q is the same rotation
  b.qz = -b.qz;
  const std::vector<PoseRow> rows = {yaw_row(kT0, 0.0, {0, 0, 0}), b};
  const auto mid = PoseTable::from_rows(rows, "p").lookup(kT0 + 50, 100);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(yaw_of(mid->pose), yaw / 2, 1e-12);
}

TEST(PoseTable, NoPoseBeyondMaxGapOrOutsideTheTable) {
  const std::vector<PoseRow> rows = {yaw_row(kT0, 0, {0, 0, 0}), yaw_row(kT0 + 60'000'000, 0, {1, 0, 0})};
  const PoseTable table = PoseTable::from_rows(rows, "city_SE3_egovehicle.feather");
  EXPECT_FALSE(table.lookup(kT0 + 30'000'000, 50'000'000).has_value());
  EXPECT_TRUE(table.lookup(kT0 + 30'000'000, 60'000'000).has_value());  // the gap limit is inclusive
  EXPECT_FALSE(table.lookup(kT0 - 1, 1'000'000'000).has_value());       // never extrapolates
  EXPECT_FALSE(table.lookup(kT0 + 60'000'001, 1'000'000'000).has_value());
  try {
    table.at(kT0 + 30'000'000, 50'000'000);
    FAIL() << "expected tbv::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "city_SE3_egovehicle.feather");
    EXPECT_NE(e.problem().find("more than 50000000 ns apart"), std::string::npos) << e.what();
  }
}

TEST(PoseTable, RejectsNanZeroNormAndUnorderedRowsNamingFileAndRow) {
  std::vector<PoseRow> rows = {yaw_row(kT0, 0, {0, 0, 0}), yaw_row(kT0 + 1, 0, {0, 0, 0}),
                               yaw_row(kT0 + 2, 0, {0, 0, 0})};
  auto problem_of = [&](const std::vector<PoseRow>& r) {
    try {
      PoseTable::from_rows(r, "log/city_SE3_egovehicle.feather");
    } catch (const Error& e) {
      EXPECT_EQ(e.where(), "log/city_SE3_egovehicle.feather");
      return e.problem();
    }
    return std::string("no error");
  };
  auto nan_rows = rows;
  nan_rows[2].qx = std::nan("");
  EXPECT_EQ(problem_of(nan_rows).rfind("row 2: quaternion", 0), 0u) << problem_of(nan_rows);
  EXPECT_NE(problem_of(nan_rows).find("not finite"), std::string::npos);
  auto zero_rows = rows;
  zero_rows[1].qw = zero_rows[1].qx = zero_rows[1].qy = zero_rows[1].qz = 0.0;
  EXPECT_NE(problem_of(zero_rows).find("row 1: quaternion (0, 0, 0, 0) has zero norm"), std::string::npos);
  auto bad_t = rows;
  bad_t[0].ty = INFINITY;
  EXPECT_NE(problem_of(bad_t).find("row 0: translation"), std::string::npos);
  auto unordered = rows;
  unordered[2].timestamp_ns = kT0 + 1;
  EXPECT_NE(problem_of(unordered).find("row 2: timestamp"), std::string::npos);
}

TEST(PoseTable, NormalisesQuaternions) {
  const std::vector<PoseRow> rows = {PoseRow{kT0, 2.0, 0.0, 0.0, 0.0, 0, 0, 0}};
  const PoseTable table = PoseTable::from_rows(rows, "p");
  EXPECT_NEAR((table.poses()[0].rotation() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
}

}  // namespace
}  // namespace tbv
