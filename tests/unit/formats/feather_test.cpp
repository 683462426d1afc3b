#include "formats/feather.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>

#include "core/error.h"
#include "core/files.h"
#include "test_support.h"

namespace tbv::feather {
namespace {

namespace fs = std::filesystem;

fs::path sample_log(const fs::path& data) {
  return data / "av2_sensor" / tbv::testing::kSampleLogId;
}

// The message of the tbv::Error thrown by f, or "" when nothing is thrown.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const tbv::Error& e) {
    return e.what();
  }
  return "";
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

std::int32_t load_i32(const std::string& bytes, std::size_t pos) {
  std::int32_t v;
  std::memcpy(&v, bytes.data() + pos, 4);
  return v;
}

void store_i32(std::string& bytes, std::size_t pos, std::int32_t v) {
  std::memcpy(bytes.data() + pos, &v, 4);
}

void expect_same_table(const Table& a, const Table& b) {
  ASSERT_EQ(a.num_rows(), b.num_rows());
  ASSERT_EQ(a.num_columns(), b.num_columns());
  for (std::size_t i = 0; i < a.num_columns(); ++i)
    EXPECT_TRUE(a.columns()[i] == b.columns()[i]) << "column " << a.columns()[i].name();
  EXPECT_EQ(a.metadata(), b.metadata());
}

// ---- the real sample files ------------------------------------------------------------------

TEST(FeatherSample, ReadsEveryFeatherFileWithKnownRowCounts) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  // Row counts and batch counts, keyed by the path relative to the data folder.
  const std::string log = std::string("av2_sensor/") + tbv::testing::kSampleLogId;
  const std::map<std::string, std::pair<std::size_t, std::size_t>> expected = {
      {log + "/calibration/intrinsics.feather", {9, 1}},
      {log + "/calibration/egovehicle_SE3_sensor.feather", {11, 1}},
      {log + "/city_SE3_egovehicle.feather", {2706, 1}},
      {log + "/sensors/lidar/315966265259836000.feather", {99229, 2}},
      {log + "/sensors/lidar/315966265360032000.feather", {99466, 2}},
      {"av2_sensor/dummy/calibration/egovehicle_SE3_sensor.feather", {11, 1}},
      {"av2_sensor/dummy/sensors/lidar/315968663259918000.feather", {2, 1}},
      {"av2_sensor/test_log/calibration/egovehicle_SE3_sensor.feather", {11, 1}},
      {"av2_sensor/test_log/calibration/intrinsics.feather", {9, 1}},
  };
  std::set<std::string> seen;
  for (const auto& entry : fs::recursive_directory_iterator(data)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".feather") continue;
    const std::string rel = fs::relative(entry.path(), data).generic_string();
    SCOPED_TRACE(rel);
    const Table table = Table::read_file(entry.path());
    seen.insert(rel);
    auto it = expected.find(rel);
    ASSERT_NE(it, expected.end()) << "unexpected sample file";
    EXPECT_EQ(table.num_rows(), it->second.first);
    EXPECT_EQ(table.num_batches(), it->second.second);
    for (const auto& column : table.columns()) {
      EXPECT_EQ(column.size(), table.num_rows());
      EXPECT_EQ(column.null_count(), 0u);
    }
    ASSERT_EQ(table.metadata().size(), 1u);
    EXPECT_EQ(table.metadata()[0].first, "pandas");
    EXPECT_NE(table.metadata()[0].second.find("\"creator\""), std::string::npos);
  }
  EXPECT_EQ(seen.size(), expected.size());
}

TEST(FeatherSample, IntrinsicsRowZeroMatchesKnownValues) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Table t = Table::read_file(sample_log(data) / "calibration/intrinsics.feather");
  ASSERT_EQ(t.num_rows(), 9u);
  EXPECT_EQ(t.strings("sensor_name")[0], "ring_front_center");
  EXPECT_EQ(t.values<double>("fx_px")[0], 1776.0414843455);
  EXPECT_EQ(t.values<double>("fy_px")[0], 1776.0414843455);
  EXPECT_EQ(t.values<double>("cx_px")[0], 777.9905731522801);
  EXPECT_EQ(t.values<double>("cy_px")[0], 1013.5243245107571);
  EXPECT_EQ(t.values<double>("k1")[0], -0.24073199487285743);
  EXPECT_EQ(t.column("height_px").type(), Type::UInt16);
  EXPECT_EQ(t.column("width_px").type(), Type::UInt16);
  EXPECT_EQ(t.values<std::uint16_t>("height_px")[0], 2048);
  EXPECT_EQ(t.values<std::uint16_t>("width_px")[0], 1550);
  // height_px comes before width_px in the file.
  std::vector<std::string> names;
  for (const auto& c : t.columns()) names.push_back(c.name());
  const std::vector<std::string> expected = {"sensor_name", "fx_px", "fy_px", "cx_px",     "cy_px",
                                             "k1",          "k2",    "k3",    "height_px", "width_px"};
  EXPECT_EQ(names, expected);
  // The other eight cameras are landscape.
  for (std::size_t i = 1; i < 9; ++i) EXPECT_EQ(t.values<std::uint16_t>("width_px")[i], 2048);
}

TEST(FeatherSample, ExtrinsicsUpLidarMatchesKnownValues) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Table t = Table::read_file(sample_log(data) / "calibration/egovehicle_SE3_sensor.feather");
  const auto names = t.strings("sensor_name");
  ASSERT_EQ(names.size(), 11u);
  EXPECT_EQ(names[0], "ring_front_center");
  EXPECT_EQ(names[10], "down_lidar");
  const auto row =
      static_cast<std::size_t>(std::find(names.begin(), names.end(), "up_lidar") - names.begin());
  ASSERT_EQ(row, 9u);
  EXPECT_EQ(t.values<double>("qw")[row], 0.9999870714742982);
  EXPECT_EQ(t.values<double>("qx")[row], 0.0);
  EXPECT_EQ(t.values<double>("qy")[row], 0.0);
  EXPECT_EQ(t.values<double>("qz")[row], -0.005084966495157445);
  EXPECT_EQ(t.values<double>("tx_m")[row], 1.35018);
  EXPECT_EQ(t.values<double>("ty_m")[row], 0.0);
  EXPECT_EQ(t.values<double>("tz_m")[row], 1.64042);
}

TEST(FeatherSample, LidarSweepMatchesKnownValues) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Table t = Table::read_file(sample_log(data) / "sensors/lidar/315966265259836000.feather");
  ASSERT_EQ(t.num_rows(), 99229u);
  EXPECT_EQ(t.num_batches(), 2u);
  EXPECT_EQ(t.column("x").type(), Type::Float16);
  EXPECT_EQ(t.column("intensity").type(), Type::UInt8);
  EXPECT_EQ(t.column("laser_number").type(), Type::UInt8);
  EXPECT_EQ(t.column("offset_ns").type(), Type::Int32);
  EXPECT_EQ(t.floats("x")[0], -1.537109375f);
  EXPECT_EQ(t.floats("y")[0], 3.060546875f);
  EXPECT_EQ(t.floats("z")[0], -0.322509765625f);
  EXPECT_EQ(t.doubles("x")[0], -1.537109375);
  EXPECT_EQ(t.values<std::uint8_t>("intensity")[0], 10);
  EXPECT_EQ(t.values<std::uint8_t>("laser_number")[0], 31);
  EXPECT_EQ(t.values<std::int32_t>("offset_ns")[0], 2654000);
  // Whole-column facts across the batch boundary (row 65,536).
  const auto lasers = t.values<std::uint8_t>("laser_number");
  EXPECT_EQ(std::set<std::uint8_t>(lasers.begin(), lasers.end()).size(), 64u);
  EXPECT_EQ(*std::max_element(lasers.begin(), lasers.end()), 63);
  const auto offsets = t.values<std::int32_t>("offset_ns");
  EXPECT_TRUE(std::is_sorted(offsets.begin(), offsets.end()));
  EXPECT_LT(offsets.back(), 106'200'000);
  EXPECT_GT(offsets.back(), 100'000'000);
  const auto intensity = t.values<std::uint8_t>("intensity");
  EXPECT_EQ(*std::max_element(intensity.begin(), intensity.end()), 255);
  const auto xs = t.floats("x");
  float max_abs_x = 0;
  for (float x : xs) max_abs_x = std::max(max_abs_x, std::fabs(x));
  EXPECT_GT(max_abs_x, 150.0f);
  EXPECT_LT(max_abs_x, 220.0f);
}

TEST(FeatherSample, PosesRowZeroMatchesKnownValues) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Table t = Table::read_file(sample_log(data) / "city_SE3_egovehicle.feather");
  ASSERT_EQ(t.num_rows(), 2706u);
  const auto ts = t.values<std::int64_t>("timestamp_ns");
  EXPECT_EQ(ts[0], 315966253572412942);
  EXPECT_EQ(ts[2705], 315966269522412935);
  EXPECT_TRUE(std::is_sorted(ts.begin(), ts.end()));
  EXPECT_EQ(t.values<double>("tx_m")[0], 5172.668216028519);
  EXPECT_EQ(t.values<double>("ty_m")[0], 2419.102799750701);
  EXPECT_EQ(t.values<double>("tz_m")[0], 66.92979846582436);
  // Both sweep timestamps are pose rows (0-based 1983 and 2000).
  EXPECT_EQ(ts[1983], 315966265259836000);
  EXPECT_EQ(ts[2000], 315966265360032000);
}

TEST(FeatherSample, DummySweepHasTwoPoints) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Table t = Table::read_file(data / "av2_sensor/dummy/sensors/lidar/315968663259918000.feather");
  ASSERT_EQ(t.num_rows(), 2u);
  const auto lasers = t.values<std::uint8_t>("laser_number");
  EXPECT_EQ(lasers[0], 19);
  EXPECT_EQ(lasers[1], 3);
}

TEST(FeatherSample, RealFilesSurviveWriteAndRead) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  tbv::testing::ScratchDir dir;
  for (const char* rel : {"calibration/intrinsics.feather", "calibration/egovehicle_SE3_sensor.feather",
                          "city_SE3_egovehicle.feather", "sensors/lidar/315966265259836000.feather"}) {
    SCOPED_TRACE(rel);
    const Table original = Table::read_file(sample_log(data) / rel);
    for (Compression compression : {Compression::Lz4Frame, Compression::None, Compression::Zstd}) {
      const fs::path out = dir / "copy.feather";
      write_file(original, out, {compression, 65536});
      const Table copy = Table::read_file(out);
      expect_same_table(original, copy);
      EXPECT_EQ(copy.num_batches(), original.num_batches());
      EXPECT_EQ(copy.source(), out.string());
    }
  }
}

// ---- round trips of every type ------------------------------------------------------------

Table every_type_table(std::size_t rows) {
  std::vector<std::int8_t> i8(rows);
  std::vector<std::int16_t> i16(rows);
  std::vector<std::int32_t> i32(rows);
  std::vector<std::int64_t> i64(rows);
  std::vector<std::uint8_t> u8(rows);
  std::vector<std::uint16_t> u16(rows);
  std::vector<std::uint32_t> u32(rows);
  std::vector<std::uint64_t> u64(rows);
  std::vector<float> f16(rows), f32(rows);
  std::vector<double> f64(rows);
  std::vector<bool> flags(rows);
  std::vector<std::string> text(rows);
  std::vector<bool> some_null(rows), many_null(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    const auto k = static_cast<std::int64_t>(i);
    i8[i] = static_cast<std::int8_t>(k * 7 - 100);
    i16[i] = static_cast<std::int16_t>(k * 31 - 30000);
    i32[i] = static_cast<std::int32_t>(k * 40503 - 2000000000);
    i64[i] = k * 1'000'000'007LL - 315966253572412942LL;
    u8[i] = static_cast<std::uint8_t>(i * 13);
    u16[i] = static_cast<std::uint16_t>(i * 257);
    u32[i] = static_cast<std::uint32_t>(i * 2654435761u);
    u64[i] = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull;
    f16[i] = static_cast<float>(k % 2001 - 1000) * 0.125f;
    f32[i] = static_cast<float>(k) * 0.001f - 7.5f;
    f64[i] = static_cast<double>(k) * 1e-3 + 5172.668216028519;
    flags[i] = (i % 3) == 1;
    text[i] = (i % 5 == 0) ? std::string() : "row" + std::to_string(i);
    some_null[i] = (i % 97) != 0;
    many_null[i] = (i % 2) == 0;
  }
  Table t;
  t.add_column(Column::int8s("i8", i8));
  t.add_column(Column::int16s("i16", i16));
  t.add_column(Column::int32s("i32", i32));
  t.add_column(Column::int64s("i64", i64));
  t.add_column(Column::uint8s("u8", u8));
  t.add_column(Column::uint16s("u16", u16));
  t.add_column(Column::uint32s("u32", u32));
  t.add_column(Column::uint64s("u64", u64));
  t.add_column(Column::float16s("f16", f16));
  t.add_column(Column::float32s("f32", f32));
  t.add_column(Column::float64s("f64", f64));
  std::unique_ptr<bool[]> flag_array(new bool[rows]);
  std::copy(flags.begin(), flags.end(), flag_array.get());
  t.add_column(Column::bools("flag", std::span<const bool>(flag_array.get(), rows)));
  t.add_column(Column::utf8("text", text));
  // Nulls in a fixed-width, a bool and a string column.
  Column nullable_f64 = Column::float64s("f64_nulls", f64);
  nullable_f64.set_validity(some_null);
  t.add_column(std::move(nullable_f64));
  Column nullable_flag = Column::bools("flag_nulls", std::span<const bool>(flag_array.get(), rows));
  nullable_flag.set_validity(many_null);
  t.add_column(std::move(nullable_flag));
  Column nullable_text = Column::utf8("text_nulls", text);
  nullable_text.set_validity(some_null);
  t.add_column(std::move(nullable_text));
  t.add_metadata("pandas", R"({"columns": []})");
  t.add_metadata("tbvgen", "round trip");
  return t;
}

class FeatherRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(FeatherRoundTrip, EveryTypeWithNullsInSeveralBatches) {
  const std::size_t rows = 150000;
  const Table original = every_type_table(rows);
  const std::string bytes = write_bytes(original, {GetParam(), 65536});
  const Table copy = Table::read_bytes(bytes, "memory");
  expect_same_table(original, copy);
  EXPECT_EQ(copy.num_batches(), 3u);
  EXPECT_EQ(copy.column("f64_nulls").null_count(), (rows + 96) / 97);
  EXPECT_EQ(copy.column("flag_nulls").null_count(), rows / 2);
  EXPECT_FALSE(copy.column("text_nulls").is_valid(97));
  EXPECT_TRUE(copy.column("text_nulls").is_valid(98));
  EXPECT_TRUE(copy.column("text").is_valid(97));
  EXPECT_EQ(copy.column("text").string_at(149999), "row149999");
  EXPECT_EQ(copy.column("text").string_at(5), "");
  EXPECT_EQ(copy.values<std::int64_t>("i64")[100000], 100000 * 1'000'000'007LL - 315966253572412942LL);
  EXPECT_EQ(copy.values<std::uint8_t>("flag")[1], 1);
  EXPECT_EQ(copy.values<std::uint8_t>("flag")[2], 0);
  EXPECT_EQ(copy.floats("f16")[3], static_cast<float>(3 - 1000) * 0.125f);
  EXPECT_EQ(copy.doubles("u64")[1], static_cast<double>(0x9E3779B97F4A7C15ull));
  // Deterministic: the same table always gives the same bytes.
  EXPECT_EQ(write_bytes(original, {GetParam(), 65536}), bytes);
}

TEST_P(FeatherRoundTrip, TinyBatchesAndOddSizes) {
  for (std::size_t rows : {1u, 7u, 8u, 9u, 64u, 65u}) {
    const Table original = every_type_table(rows);
    for (std::size_t batch : {1u, 3u, 8u, 1000u}) {
      SCOPED_TRACE(::testing::Message() << rows << " rows, batches of " << batch);
      const Table copy = Table::read_bytes(write_bytes(original, {GetParam(), batch}), "memory");
      expect_same_table(original, copy);
      EXPECT_EQ(copy.num_batches(), (rows + batch - 1) / batch);
    }
  }
}

TEST_P(FeatherRoundTrip, EmptyTables) {
  Table no_columns;
  const Table a = Table::read_bytes(write_bytes(no_columns, {GetParam(), 10}), "memory");
  EXPECT_EQ(a.num_columns(), 0u);
  EXPECT_EQ(a.num_rows(), 0u);
  const Table no_rows = every_type_table(0);
  const Table b = Table::read_bytes(write_bytes(no_rows, {GetParam(), 10}), "memory");
  expect_same_table(no_rows, b);
  EXPECT_EQ(b.column("text").strings().size(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Codecs, FeatherRoundTrip,
                         ::testing::Values(Compression::None, Compression::Lz4Frame, Compression::Zstd),
                         [](const auto& info) {
                           switch (info.param) {
                             case Compression::None: return std::string("None");
                             case Compression::Lz4Frame: return std::string("Lz4Frame");
                             case Compression::Zstd: return std::string("Zstd");
                           }
                           return std::string("Unknown");
                         });

TEST(FeatherWriter, WritesTheIpcFileLayout) {
  const Table t = every_type_table(1000);
  const std::string bytes = write_bytes(t, {Compression::Lz4Frame, 300});
  ASSERT_GT(bytes.size(), 32u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("ARROW1\0\0", 8));
  EXPECT_EQ(bytes.substr(bytes.size() - 6), "ARROW1");
  EXPECT_EQ(bytes.size() % 8, 2u);  // 8-aligned footer, then int32 length and 6-byte magic
  // Schema message right after the magic, continuation word first, 8-byte aligned.
  EXPECT_EQ(load_i32(bytes, 8), -1);
  const std::int32_t schema_length = load_i32(bytes, 12);
  EXPECT_EQ((8 + schema_length) % 8, 0);
  // The first record batch message follows; the footer sits after the end-of-stream marker.
  EXPECT_EQ(load_i32(bytes, 16 + static_cast<std::size_t>(schema_length)), -1);
  const std::int32_t footer_length = load_i32(bytes, bytes.size() - 10);
  const std::size_t footer = bytes.size() - 10 - static_cast<std::size_t>(footer_length);
  EXPECT_EQ(footer % 8, 0u);
  EXPECT_EQ(bytes.substr(footer - 8, 8), std::string("\xFF\xFF\xFF\xFF\0\0\0\0", 8));
}

TEST(FeatherWriter, WriteFileIsAtomicAndReadable) {
  tbv::testing::ScratchDir dir;
  const fs::path path = dir / "sub/table.feather";
  write_file(every_type_table(10), path);
  const Table t = Table::read_file(path);
  EXPECT_EQ(t.num_rows(), 10u);
  EXPECT_EQ(tbv::read_file(path), write_bytes(every_type_table(10)));
}

TEST(FeatherWriter, RejectsInconsistentColumns) {
  Table t;
  const std::vector<std::int64_t> three = {1, 2, 3};
  const std::vector<std::int64_t> two = {1, 2};
  t.add_column(Column::int64s("a", three));
  EXPECT_NE(error_of([&] { t.add_column(Column::int64s("b", two)); }).find("has 2 rows, the table has 3"),
            std::string::npos);
  EXPECT_NE(error_of([&] { t.add_column(Column::int64s("a", three)); }).find("already"), std::string::npos);
  EXPECT_NE(error_of([&] { Column::from_raw("r", Type::Int32, 3, std::vector<std::uint8_t>(11)); }), "");
  EXPECT_NE(error_of([&] { write_bytes(t, {Compression::None, 0}); }), "");
}

// ---- corrupt input ------------------------------------------------------------------------

class FeatherCorruption : public ::testing::Test {
 protected:
  void SetUp() override { bytes_ = write_bytes(every_type_table(300), {Compression::Lz4Frame, 128}); }
  // Reads `bytes` and returns the error message ("" if it read fine), checking that a failure
  // names the source.
  static std::string read_error(const std::string& bytes, const std::string& where = "corrupt.feather") {
    try {
      const Table t = Table::read_bytes(bytes, where);
      for (const auto& c : t.columns()) {  // touch everything
        if (c.type() == Type::Utf8)
          (void)c.strings();
        else
          (void)c.to_doubles();
      }
    } catch (const tbv::Error& e) {
      EXPECT_EQ(e.where(), where) << e.what();
      EXPECT_TRUE(starts_with(e.what(), where + ": ")) << e.what();
      return e.what();
    }
    return "";
  }
  std::string bytes_;
};

TEST_F(FeatherCorruption, EveryTruncationFails) {
  ASSERT_EQ(read_error(bytes_), "");
  for (std::size_t length = 0; length < bytes_.size(); ++length)
    EXPECT_NE(read_error(bytes_.substr(0, length)), "") << "length " << length;
}

TEST_F(FeatherCorruption, TruncatedBodyWithIntactFooterFails) {
  // Cut bytes out of the middle (the record batch bodies) and keep the tail: offsets now point
  // at the wrong places or past the end.
  for (std::size_t cut : {1u, 8u, 64u, 1000u}) {
    std::string damaged = bytes_.substr(0, bytes_.size() / 2) + bytes_.substr(bytes_.size() / 2 + cut);
    EXPECT_NE(read_error(damaged), "") << "cut " << cut;
  }
}

TEST_F(FeatherCorruption, BadMagicFails) {
  std::string start = bytes_;
  start[0] = 'X';
  EXPECT_NE(read_error(start).find("no ARROW1 magic at the start"), std::string::npos);
  std::string end = bytes_;
  end[end.size() - 1] = 'X';
  EXPECT_NE(read_error(end).find("no ARROW1 magic at the end"), std::string::npos);
  EXPECT_NE(read_error("ARROW1").find("only 6 bytes"), std::string::npos);
  EXPECT_NE(read_error(""), "");
}

TEST_F(FeatherCorruption, FooterLengthOutOfRangeFails) {
  for (std::int32_t length :
       {0, -1, -100000, std::numeric_limits<std::int32_t>::max(), static_cast<std::int32_t>(bytes_.size()),
        static_cast<std::int32_t>(bytes_.size() - 17)}) {
    std::string damaged = bytes_;
    store_i32(damaged, damaged.size() - 10, length);
    EXPECT_NE(read_error(damaged).find("corrupt footer"), std::string::npos) << length;
  }
  // Pointing the footer a little off gives garbage offsets, which must be caught too.
  for (std::int32_t delta : {-8, -4, -1, 1, 4, 8}) {
    std::string damaged = bytes_;
    store_i32(damaged, damaged.size() - 10, load_i32(bytes_, bytes_.size() - 10) + delta);
    EXPECT_NE(read_error(damaged), "") << delta;
  }
}

TEST_F(FeatherCorruption, EveryFlippedByteFailsCleanlyOrReads) {
  // Every flipped byte must either give a tbv::Error or a valid table; never a crash
  // or an over-read (run under -fsanitize=address,undefined to check the latter).
  for (Compression compression : {Compression::Lz4Frame, Compression::Zstd, Compression::None}) {
    const std::string small = write_bytes(every_type_table(20), {compression, 8});
    std::size_t failures = 0;
    const std::uint8_t masks[] = {0x01, 0x80, 0xFF};  // low bit, high bit, whole byte, in turn
    for (std::size_t i = 0; i < small.size(); ++i) {
      std::string damaged = small;
      damaged[i] = static_cast<char>(damaged[i] ^ masks[i % 3]);
      failures += read_error(damaged).empty() ? 0 : 1;
    }
    EXPECT_GT(failures, small.size() / 10);  // flips in metadata and framing are detected
  }
}

TEST_F(FeatherCorruption, FlippedLz4BlockFails) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path path = sample_log(data) / "calibration/intrinsics.feather";
  const std::string original = tbv::read_file(path);
  // §2.8: the body starts at 2480; buffer 1 (sensor_name offsets) is at body offset 0: an 8-byte
  // length prefix, then the LZ4 frame: magic, FLG, BD, header checksum, then the block size.
  const std::size_t frame = 2480 + 8;
  ASSERT_EQ(original.substr(frame, 4), std::string("\x04\x22\x4d\x18", 4));
  ASSERT_EQ(static_cast<std::uint8_t>(original[frame + 4]) & 0x09, 0);  // no content size, no dict id
  const std::size_t block_size = frame + 7;
  {
    std::string damaged = original;  // mark the compressed block as stored
    damaged[block_size + 3] = static_cast<char>(damaged[block_size + 3] ^ 0x80);
    const std::string message = read_error(damaged, path.string());
    EXPECT_NE(message.find("column 'sensor_name'"), std::string::npos) << message;
  }
  {
    std::string damaged = original;  // a block longer than the buffer
    damaged[block_size + 1] = static_cast<char>(damaged[block_size + 1] ^ 0x40);
    EXPECT_NE(read_error(damaged, path.string()).find("LZ4"), std::string::npos);
  }
  {
    std::string damaged = original;  // the frame magic itself
    damaged[frame] = static_cast<char>(damaged[frame] ^ 0x01);
    EXPECT_NE(read_error(damaged, path.string()).find("LZ4 frame"), std::string::npos);
  }
  {
    std::string damaged = original;  // the stated uncompressed length
    damaged[2480] = static_cast<char>(damaged[2480] + 1);
    EXPECT_NE(read_error(damaged, path.string()), "");
  }
}

TEST_F(FeatherCorruption, MissingColumnAndWrongTypeNameTheFile) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path path = sample_log(data) / "sensors/lidar/315966265259836000.feather";
  const Table t = Table::read_file(path);
  EXPECT_EQ(error_of([&] { t.column("rgb"); }), path.string() + ": column 'rgb' is missing");
  EXPECT_EQ(error_of([&] { t.values<std::int64_t>("x"); }),
            path.string() + ": column 'x' has type float16, expected int64");
  EXPECT_EQ(error_of([&] { t.values<std::uint16_t>("offset_ns"); }),
            path.string() + ": column 'offset_ns' has type int32, expected uint16 or float16");
  EXPECT_EQ(error_of([&] { t.strings("intensity"); }),
            path.string() + ": column 'intensity' has type uint8, expected utf8");
  EXPECT_EQ(error_of([&] { t.column("x").values<double>(); }),
            path.string() + ": column 'x' has type float16, expected float64");
  EXPECT_EQ(t.values<std::uint16_t>("x").size(), 99229u);  // raw float16 bits are allowed
  EXPECT_FALSE(t.has_column("rgb"));
  EXPECT_TRUE(t.has_column("offset_ns"));
}

TEST_F(FeatherCorruption, UnsupportedTypesAreRejectedByName) {
  Table t;
  const std::vector<std::int64_t> v = {1, 2, 3};
  t.add_column(Column::int64s("zzcolumn", v));
  const std::string bytes = write_bytes(t, {Compression::None, 10});
  // The writer lays a Field table out as soffset, name, type, children, nullable, type_type and
  // puts the name string right after it, so type_type sits 7 bytes before the name's characters.
  for (std::uint8_t tag : {4, 10, 12, 13, 20, 99}) {
    std::string patched = bytes;
    int patched_count = 0;
    for (std::size_t pos = patched.find("zzcolumn"); pos != std::string::npos;
         pos = patched.find("zzcolumn", pos + 1)) {
      ASSERT_EQ(patched[pos - 7], 2) << "writer layout changed";  // Int
      patched[pos - 7] = static_cast<char>(tag);
      ++patched_count;
    }
    ASSERT_EQ(patched_count, 2);  // schema message and footer
    const std::string message = read_error(patched, "typed.feather");
    EXPECT_NE(message.find("column 'zzcolumn' has unsupported Arrow type"), std::string::npos) << message;
    if (tag == 10) {
      EXPECT_NE(message.find("Timestamp"), std::string::npos);
    }
    if (tag == 20) {
      EXPECT_NE(message.find("LargeUtf8"), std::string::npos);
    }
  }
}

TEST(FeatherFuzzCorpus, ValidSeedsReadAndBadSeedsFail) {
  // The seeds in tests/fuzz/corpus/feather were written by this writer (valid_*) or damaged
  // copies of them (bad_*); keep them meaningful as the code evolves.
  const fs::path corpus = tbv::testing::source_dir() / "tests/fuzz/corpus/feather";
  std::size_t valid = 0, bad = 0;
  for (const auto& entry : fs::directory_iterator(corpus)) {
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const std::string message = error_of([&] { Table::read_file(entry.path()); });
    if (starts_with(name, "valid_")) {
      EXPECT_EQ(message, "");
      ++valid;
    } else {
      EXPECT_TRUE(starts_with(message, entry.path().string() + ": ")) << message;
      ++bad;
    }
  }
  EXPECT_GE(valid, 5u);
  EXPECT_GE(bad, 5u);
  const Table lidar = Table::read_file(corpus / "valid_lidar_like_lz4.seed");
  EXPECT_EQ(lidar.num_batches(), 2u);
  EXPECT_EQ(lidar.floats("x")[0], -1.537109375f);
  EXPECT_EQ(lidar.values<std::int32_t>("offset_ns")[4], 106100000);
}

// ---- float16 ------------------------------------------------------------------------------

TEST(FeatherFloat16, DecodesSpecialValues) {
  EXPECT_EQ(half_to_float(0x0000), 0.0f);
  EXPECT_TRUE(std::signbit(half_to_float(0x8000)));
  EXPECT_EQ(half_to_float(0x3c00), 1.0f);
  EXPECT_EQ(half_to_float(0xc000), -2.0f);
  EXPECT_EQ(half_to_float(0x7bff), 65504.0f);
  EXPECT_EQ(half_to_float(0x0400), std::ldexp(1.0f, -14));            // smallest normal
  EXPECT_EQ(half_to_float(0x0001), std::ldexp(1.0f, -24));            // smallest subnormal
  EXPECT_EQ(half_to_float(0x03ff), 1023.0f * std::ldexp(1.0f, -24));  // largest subnormal
  EXPECT_EQ(half_to_float(0x7c00), std::numeric_limits<float>::infinity());
  EXPECT_EQ(half_to_float(0xfc00), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(half_to_float(0x7e00)));
  EXPECT_TRUE(std::isnan(half_to_float(0x7c01)));
  EXPECT_EQ(half_to_float(0xbe26), -1.537109375f);  // lidar x of row 0
}

TEST(FeatherFloat16, EncodesWithRoundToNearestEven) {
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7bff);
  EXPECT_EQ(float_to_half(65519.0f), 0x7bff);  // below the halfway point to 65536
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);  // halfway, odd mantissa: rounds up to infinity
  EXPECT_EQ(float_to_half(1e10f), 0x7c00);
  EXPECT_EQ(float_to_half(-std::numeric_limits<float>::infinity()), 0xfc00);
  const std::uint16_t nan = float_to_half(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(nan & 0x7c00, 0x7c00);
  EXPECT_NE(nan & 0x03ff, 0);
  // A signalling NaN whose payload sits in the low bits must stay a NaN, not become infinity.
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::bit_cast<float>(0x7f800001u)))));
  // Ties: 1 + 2^-11 is halfway between 1 and 1 + 2^-10 -> even (1); 1 + 3*2^-11 -> 1 + 2^-9.
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);
  EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11) + std::ldexp(1.0f, -20)), 0x3c01);
  // Subnormals: exact ones, halfway cases to even, the 2^-25 tie to zero, and the carry into
  // the smallest normal.
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(float_to_half(std::ldexp(3.0f, -24)), 0x0003);
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -25)), 0x0000);
  EXPECT_EQ(float_to_half(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(float_to_half(std::ldexp(1.5f, -24)), 0x0002);  // 1.5 -> 2 (even)
  EXPECT_EQ(float_to_half(std::ldexp(2.5f, -24)), 0x0002);  // 2.5 -> 2 (even)
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -30)), 0x0000);
  EXPECT_EQ(float_to_half(-std::ldexp(1.0f, -24)), 0x8001);
  EXPECT_EQ(float_to_half(std::ldexp(1023.5f, -24)), 0x0400);  // rounds up into the normals
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -14)), 0x0400);
}

TEST(FeatherFloat16, EveryHalfSurvivesARoundTrip) {
  for (std::uint32_t bits = 0; bits <= 0xffff; ++bits) {
    const auto h = static_cast<std::uint16_t>(bits);
    const float f = half_to_float(h);
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(half_to_float(float_to_half(f))));
      continue;
    }
    ASSERT_EQ(float_to_half(f), h) << "bits " << bits;
  }
}

TEST(FeatherFloat16, Float16ColumnRoundsOnTheWayIn) {
  const std::vector<float> v = {0.1f, -1.537109375f, 70000.0f};
  const Column c = Column::float16s("x", v);
  const auto floats = c.to_floats();
  EXPECT_EQ(floats[0], half_to_float(0x2e66));  // 0.1 -> 0.0999755859375
  EXPECT_EQ(floats[1], -1.537109375f);
  EXPECT_TRUE(std::isinf(floats[2]));
}

}  // namespace
}  // namespace tbv::feather
