#include "formats/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/files.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

// A hand-built npy file: magic, version, header length (2 or 4 bytes), header text, data.
std::string make_npy(int major, const std::string& header, const std::string& data) {
  std::string out = "\x93NUMPY";
  out.push_back(static_cast<char>(major));
  out.push_back('\0');
  const std::size_t n = header.size();
  out.push_back(static_cast<char>(n & 0xFF));
  out.push_back(static_cast<char>((n >> 8) & 0xFF));
  if (major >= 2) {
    out.push_back(static_cast<char>((n >> 16) & 0xFF));
    out.push_back(static_cast<char>((n >> 24) & 0xFF));
  }
  return out + header + data;
}

std::string floats_le(std::initializer_list<float> values) {
  std::string out;
  for (float v : values) out.append(reinterpret_cast<const char*>(&v), 4);
  return out;
}

std::string error_of(const std::string& bytes) {
  try {
    npy::read_bytes(bytes, "t.npy");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

fs::path sample_raster(const fs::path& data, const std::string& group, const std::string& log) {
  for (const auto& entry : fs::directory_iterator(data / group / log / "map"))
    if (entry.path().extension() == ".npy") return entry.path();
  return {};
}

TEST(NpyReal, PittsburghGroundRaster) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path path = sample_raster(data, "av2_sensor", testing::kSampleLogId);
  const npy::Array array = npy::read_file(path);
  ASSERT_EQ(array.shape, (std::vector<std::size_t>{785, 880}));
  EXPECT_EQ(array.stored_dtype, npy::DType::Float16);
  EXPECT_EQ(array.rows(), 785u);
  EXPECT_EQ(array.cols(), 880u);
  ASSERT_EQ(array.values.size(), 785u * 880u);
  EXPECT_EQ(array.values[0], 63.0f);
  EXPECT_EQ(array.values[450 * 880 + 334], 66.5625f);  // the worked example of docs/log-format.md §5.3
  std::size_t finite = 0;
  float lo = 1e9f, hi = -1e9f;
  for (float v : array.values) {
    if (std::isnan(v)) continue;
    ++finite;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_EQ(finite, 433924u);  // 62.8 %
  EXPECT_EQ(lo, 42.75f);
  EXPECT_EQ(hi, 79.8125f);
}

TEST(NpyReal, RewritingReproducesTheNumpyFileByteForByte) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  for (const auto& [group, log] : {std::pair<std::string, std::string>{"av2_sensor", testing::kSampleLogId},
                                   {"tbv_maps", "gs1B8ZCv7DMi8cMt5aN5rSYjQidJXvGP__2020-07-21-Z1F0076"}}) {
    const fs::path path = sample_raster(data, group, log);
    const std::string original = read_file(path);
    const npy::Array array = npy::read_bytes(original, path.string());
    EXPECT_EQ(npy::write_bytes(array, npy::DType::Float16), original) << path;
  }
}

TEST(NpyReal, MiamiRasterHasNegativeHeights) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const npy::Array array =
      npy::read_file(sample_raster(data, "tbv_maps", "gs1B8ZCv7DMi8cMt5aN5rSYjQidJXvGP__2020-07-21-Z1F0076"));
  ASSERT_EQ(array.shape, (std::vector<std::size_t>{1311, 1276}));
  EXPECT_EQ(array.values[0], -20.140625f);
  EXPECT_EQ(array.values[700 * 1276 + 700], -20.71875f);
}

TEST(NpyRead, Version2And3HeadersAndOldSixteenByteAlignment) {
  const std::string data = floats_le({1.5f, -2.0f, 3.25f});
  const std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }  \n";
  for (int major : {1, 2, 3}) {
    const npy::Array array = npy::read_bytes(make_npy(major, header, data), "v.npy");
    ASSERT_EQ(array.shape, std::vector<std::size_t>{3}) << major;
    EXPECT_EQ(array.values, (std::vector<float>{1.5f, -2.0f, 3.25f}));
    EXPECT_EQ(array.stored_dtype, npy::DType::Float32);
  }
  // Old NumPy: 16-byte alignment, so the data starts at 80 rather than 128; double quotes too.
  std::string old_header = "{\"descr\": \"<f4\", \"fortran_order\": False, \"shape\": (1, 3)}";
  old_header.append(80 - 10 - old_header.size() - 1, ' ');
  old_header += '\n';
  const npy::Array old = npy::read_bytes(make_npy(1, old_header, data), "old.npy");
  EXPECT_EQ(old.rows(), 1u);
  EXPECT_EQ(old.cols(), 3u);
  EXPECT_EQ(old.values[2], 3.25f);
}

TEST(NpyRead, Float64AndFloat16AndScalarShape) {
  double d[2] = {0.1, -1e300};
  const std::string f8(reinterpret_cast<const char*>(d), sizeof d);
  const npy::Array a8 =
      npy::read_bytes(make_npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }\n", f8), "x");
  EXPECT_EQ(a8.stored_dtype, npy::DType::Float64);
  EXPECT_EQ(a8.values[0], 0.1f);
  EXPECT_TRUE(std::isinf(a8.values[1]));
  const std::string f2("\x00\x3c\x00\x7e\x00\xc0", 6);  // 1.0, NaN, -2.0
  const npy::Array a2 =
      npy::read_bytes(make_npy(1, "{'descr': '<f2', 'fortran_order': False, 'shape': (3,), }\n", f2), "x");
  EXPECT_EQ(a2.values[0], 1.0f);
  EXPECT_TRUE(std::isnan(a2.values[1]));
  EXPECT_EQ(a2.values[2], -2.0f);
  const npy::Array scalar = npy::read_bytes(
      make_npy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (), }\n", floats_le({7.0f})), "x");
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.values, std::vector<float>{7.0f});
}

TEST(NpyRead, RejectsBadInputWithClearErrors) {
  const std::string two = floats_le({1.0f, 2.0f});
  const auto with = [&](const std::string& dict, const std::string& data) {
    return error_of(make_npy(1, dict + "\n", data));
  };
  EXPECT_EQ(with("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", two),
            "t.npy: npy dtype '>f4' is big-endian (only little-endian is supported)");
  EXPECT_EQ(with("{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", two),
            "t.npy: npy dtype '<i4' is not supported (expected '<f2', '<f4' or '<f8')");
  EXPECT_EQ(with("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", two),
            "t.npy: npy array is in Fortran order (only C order is supported)");
  EXPECT_EQ(with("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", two),
            "t.npy: npy data has 8 bytes but shape (3,) of '<f4' needs 3 x 4");
  EXPECT_EQ(with("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", two),
            "t.npy: npy data has 8 bytes but shape (1,) of '<f4' needs 1 x 4");
  EXPECT_NE(with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, -1), }", two).find("bad shape"),
            std::string::npos);
  EXPECT_NE(with("{'descr': '<f4', 'fortran_order': False, 'shape': (2.0,), }", two).find("bad shape"),
            std::string::npos);
  EXPECT_NE(with("{'descr': '<f4', 'fortran_order': False}", two).find("lacks"), std::string::npos);
  EXPECT_NE(
      with("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'extra': 1}", two).find("unexpected key"),
      std::string::npos);
  EXPECT_NE(
      with("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999, 99999999999, 99999999999), }",
           two)
          .find("npy"),
      std::string::npos);
  EXPECT_EQ(error_of("not numpy at all"), "t.npy: not an npy file (bad magic)");
  std::string v4 = make_npy(1, "{}", "");
  v4[6] = 4;
  EXPECT_EQ(error_of(v4), "t.npy: npy format version 4.0 is not supported");
  std::string long_header = make_npy(1, "{'descr': '<f4'}", "");
  long_header[8] = '\x7f';
  EXPECT_NE(error_of(long_header).find("runs past the end"), std::string::npos);
  EXPECT_EQ(error_of(std::string("\x93NUMPY\x02\x00\x01", 9)),
            "t.npy: npy file truncated inside the header length");
}

TEST(NpyWrite, NumpyLayoutWithSixtyFourByteAlignment) {
  npy::Array array;
  array.shape = {2, 3};
  array.values = {1, 2, 3, 4, 5, 6.5f};
  for (auto dtype : {npy::DType::Float16, npy::DType::Float32, npy::DType::Float64}) {
    const std::string bytes = npy::write_bytes(array, dtype);
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
    const std::size_t header_len =
        static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    EXPECT_EQ((10 + header_len) % 64, 0u);
    EXPECT_EQ(bytes[10 + header_len - 1], '\n');
    const npy::Array back = npy::read_bytes(bytes, "w");
    EXPECT_EQ(back.shape, array.shape);
    EXPECT_EQ(back.values, array.values);
    EXPECT_EQ(back.stored_dtype, dtype);
  }
  EXPECT_NE(npy::write_bytes(array, npy::DType::Float32).find("'shape': (2, 3), }"), std::string::npos);
  array.shape = {6};
  EXPECT_NE(npy::write_bytes(array, npy::DType::Float32).find("'shape': (6,), }"), std::string::npos);
  array.shape = {7};
  EXPECT_THROW(npy::write_bytes(array, npy::DType::Float32), Error);
}

TEST(NpyWrite, WriteFileIsReadBack) {
  testing::ScratchDir dir;
  npy::Array array;
  array.shape = {2, 2};
  array.values = {0.5f, std::nanf(""), -3.0f, 70.0f};
  npy::write_file(array, npy::DType::Float16, dir / "sub/a.npy");
  const npy::Array back = npy::read_file(dir / "sub/a.npy");
  EXPECT_EQ(back.values[0], 0.5f);
  EXPECT_TRUE(std::isnan(back.values[1]));
  EXPECT_EQ(back.values[3], 70.0f);
}

}  // namespace
}  // namespace tbv
