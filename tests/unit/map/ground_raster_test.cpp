#include "map/ground_raster.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/files.h"
#include "formats/npy.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;
constexpr const char* kMiamiLog = "gs1B8ZCv7DMi8cMt5aN5rSYjQidJXvGP__2020-07-21-Z1F0076";

fs::path find_in_map(const fs::path& log_dir, const std::string& suffix) {
  for (const auto& entry : fs::directory_iterator(log_dir / "map"))
    if (entry.path().filename().string().ends_with(suffix)) return entry.path();
  return {};
}

GroundRaster load_raster(const fs::path& log_dir) {
  return GroundRaster::load(find_in_map(log_dir, ".npy"), find_in_map(log_dir, "___img_Sim2_city.json"));
}

// A 2 x 3 raster at 1 m per cell with its origin at city (10, 20):
//   row 0: 1 2 3
//   row 1: 4 5 NaN
GroundRaster small_raster() {
  const float nan = std::nanf("");
  return GroundRaster(2, 3, {1, 2, 3, 4, 5, nan},
                      Sim2(Eigen::Matrix2d::Identity(), Eigen::Vector2d(-10, -20), 1.0));
}

TEST(GroundRasterReal, PittsburghWorkedExample) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const GroundRaster raster = load_raster(data / "av2_sensor" / testing::kSampleLogId);
  EXPECT_EQ(raster.rows(), 785u);
  EXPECT_EQ(raster.cols(), 880u);
  EXPECT_DOUBLE_EQ(raster.city_to_raster().scale(), 3.3333333333333335);
  // First pose of the log: u = 334.23, v = 450.67 -> row 450 (from y), col 334 (from x).
  const double x = 5172.668216028519, y = 2419.102799750701;
  const Eigen::Vector2d uv = raster.city_to_raster().apply({x, y});
  EXPECT_NEAR(uv.x(), 334.2260846783969, 1e-9);
  EXPECT_NEAR(uv.y(), 450.6746970856693, 1e-9);
  EXPECT_EQ(raster.height_at(x, y), 66.5625);
  EXPECT_EQ(raster.cell(450, 334), 66.5625f);
  EXPECT_EQ(raster.cell(0, 0), 63.0f);
  EXPECT_EQ(raster.cell(400, 500), 69.125f);
  EXPECT_TRUE(std::isnan(raster.cell(785, 0)));
  EXPECT_TRUE(std::isnan(raster.cell(-1, 0)));
  // The first pose's z (about 0.32 m above ground) is ground; 1 m above is not.
  EXPECT_TRUE(raster.is_ground({x, y, 66.5625 + 0.29}));
  EXPECT_FALSE(raster.is_ground({x, y, 66.5625 + 0.31}));
  EXPECT_TRUE(raster.is_ground({x, y, 40.0}));  // below the surface counts as ground
  EXPECT_TRUE(std::isnan(raster.height_at(0.0, 0.0)));
  EXPECT_FALSE(raster.is_ground({0.0, 0.0, 0.0}));  // unknown -> never ground
}

TEST(GroundRasterReal, MiamiHasFortyFourPercentFiniteNegativeHeights) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const GroundRaster raster = load_raster(data / "tbv_maps" / kMiamiLog);
  EXPECT_EQ(raster.rows(), 1311u);
  EXPECT_EQ(raster.cols(), 1276u);
  std::size_t finite = 0;
  float lo = 0, hi = -1e9f;
  for (float h : raster.heights()) {
    if (std::isnan(h)) continue;
    ++finite;
    lo = std::min(lo, h);
    hi = std::max(hi, h);
  }
  EXPECT_EQ(finite, 737660u);
  EXPECT_NEAR(static_cast<double>(finite) / (1311.0 * 1276.0), 0.441, 0.0005);
  EXPECT_EQ(lo, -23.015625f);
  EXPECT_EQ(hi, -15.28125f);
  // Centre of cell (700, 700): x = 700.5 * 0.3 + 668.1..., y = 700.5 * 0.3 - 210.2998...
  const double x = 700.5 * 0.3 + 668.10009765625, y = 700.5 * 0.3 - 210.2998046875;
  EXPECT_EQ(raster.height_at(x, y), -20.71875);
  EXPECT_DOUBLE_EQ(raster.height_bilinear(x, y), -20.71875);  // at a cell centre: that cell
}

TEST(GroundRasterLookup, TruncationRowFromYColumnFromX) {
  const GroundRaster raster = small_raster();
  EXPECT_EQ(raster.height_at(10.2, 20.9), 1.0);
  EXPECT_EQ(raster.height_at(12.99, 20.0), 3.0);  // col 2 from x
  EXPECT_EQ(raster.height_at(10.0, 21.5), 4.0);   // row 1 from y
  // -1 < u < 0 truncates to column 0 (C truncation, not floor): still inside.
  EXPECT_EQ(raster.height_at(9.5, 20.5), 1.0);
  EXPECT_EQ(raster.height_at(10.5, 19.5), 1.0);
  EXPECT_TRUE(std::isnan(raster.height_at(8.9, 20.5)));   // u = -1.1 -> col -1
  EXPECT_TRUE(std::isnan(raster.height_at(13.0, 20.5)));  // col 3
  EXPECT_TRUE(std::isnan(raster.height_at(12.5, 21.5)));  // NaN cell
  EXPECT_TRUE(std::isnan(raster.height_at(1e300, 0)));
  EXPECT_TRUE(std::isnan(raster.height_at(std::nan(""), 20.5)));
}

TEST(GroundRasterLookup, BilinearBetweenCellCentres) {
  const GroundRaster raster = small_raster();
  EXPECT_DOUBLE_EQ(raster.height_bilinear(10.5, 20.5), 1.0);  // centre of (0, 0)
  EXPECT_DOUBLE_EQ(raster.height_bilinear(11.0, 20.5), 1.5);  // halfway to (0, 1)
  EXPECT_DOUBLE_EQ(raster.height_bilinear(10.5, 21.0), 2.5);  // halfway to (1, 0)
  EXPECT_DOUBLE_EQ(raster.height_bilinear(11.0, 21.0), 3.0);  // mean of 1, 2, 4, 5
  EXPECT_DOUBLE_EQ(raster.height_bilinear(10.75, 20.75), 1.0 + 0.25 * 1 + 0.25 * 3);
  EXPECT_TRUE(std::isnan(raster.height_bilinear(12.0, 21.0)));  // touches the NaN cell
  EXPECT_TRUE(std::isnan(raster.height_bilinear(10.2, 20.5)));  // left of the first centre: outside
}

TEST(GroundRasterLookup, IsGroundThreshold) {
  const GroundRaster raster = small_raster();
  EXPECT_TRUE(raster.is_ground({11.5, 20.5, 2.29}));
  EXPECT_FALSE(raster.is_ground({11.5, 20.5, 2.31}));
  EXPECT_TRUE(raster.is_ground({11.5, 20.5, -100}));
  EXPECT_TRUE(raster.is_ground({11.5, 20.5, 2.9}, 1.0));
  EXPECT_FALSE(raster.is_ground({12.5, 21.5, 0}));  // NaN cell
}

TEST(GroundRasterLoad, RejectsWrongShapesAndCounts) {
  EXPECT_THROW(GroundRaster(2, 2, {1, 2, 3}, Sim2()), Error);
  testing::ScratchDir dir;
  npy::Array flat;
  flat.shape = {4};
  flat.values = {1, 2, 3, 4};
  npy::write_file(flat, npy::DType::Float16, dir / "flat.npy");
  write_file_atomic(dir / "sim2.json", R"({"R": [1, 0, 0, 1], "t": [0, 0], "s": 2})");
  try {
    GroundRaster::load(dir / "flat.npy", dir / "sim2.json");
    FAIL() << "a 1-D raster must be rejected";
  } catch (const Error& e) {
    EXPECT_EQ(e.problem(), "ground raster must be 2-D (rows, cols), got 1 dimension(s)");
  }
  npy::Array square;
  square.shape = {2, 2};
  square.values = {1, 2, 3, 4};
  npy::write_file(square, npy::DType::Float32, dir / "square.npy");
  const GroundRaster raster = GroundRaster::load(dir / "square.npy", dir / "sim2.json");
  EXPECT_EQ(raster.height_at(0.6, 0.1), 2.0);  // s = 2: u = 1.2 -> col 1, v = 0.2 -> row 0
}

}  // namespace
}  // namespace tbv
