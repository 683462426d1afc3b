// tbv-rasterize and tbv-perturb end to end: the real executables on the real AV2 sample log
// (after tbv-ingest with configs/test.yaml), their records, rasters, sidecars and yields, and
// byte-identical outputs across runs with different thread counts.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <map>

#include "core/files.h"
#include "core/manifest.h"
#include "map/change_type.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::kSampleLogId;

std::string quoted(const fs::path& p) {
  return testing::shell_quote(p);
}

testing::CommandResult run_stage(const std::string& stage, const fs::path& out, const fs::path& log,
                                 const std::string& extra = "") {
  const std::string command = quoted(fs::path(TBV_BIN_DIR) / ("tbv-" + stage)) + " --config " +
                              quoted(testing::source_dir() / "configs" / "test.yaml") + " --out " +
                              quoted(out) + " " + extra + " " + quoted(log);
  return testing::run_command(command);
}

/// Runs ingest, rasterize and perturb into `out`; fails the test on a non-zero exit.
void run_map_stages(const fs::path& out, const fs::path& log, const std::string& extra) {
  for (const std::string stage : {"ingest", "rasterize", "perturb"}) {
    const auto result = run_stage(stage, out, log, stage == "ingest" ? "" : extra);
    ASSERT_EQ(result.exit_code, 0) << stage << ":\n" << result.output;
  }
}

/// Width and height from a PNG's IHDR chunk.
std::pair<int, int> png_size(const fs::path& file) {
  const std::string bytes = read_file(file);
  if (bytes.size() < 24 || bytes.compare(1, 3, "PNG") != 0) return {0, 0};
  const auto be32 = [&](std::size_t at) {
    int v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  return {be32(16), be32(20)};
}

std::vector<std::int64_t> frame_timestamps(const fs::path& out) {
  const json shard = json::parse(read_file(out / kSampleLogId / "ingest" / "log.json"));
  std::vector<std::int64_t> ts;
  for (const auto& f : shard.at("frames")) ts.push_back(f.at("timestamp_ns").get<std::int64_t>());
  return ts;
}

/// Every file of a stage folder (relative path -> bytes).
std::map<std::string, std::string> stage_files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_file(e.path());
  return files;
}

TEST(MapStagesE2E, RasterizeAndPerturbTheSampleLog) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::ScratchDir scratch;
  const fs::path log = data / "av2_sensor" / kSampleLogId;
  const fs::path out = scratch / "out";
  run_map_stages(out, log, "--threads 2 --preview");
  const auto timestamps = frame_timestamps(out);
  ASSERT_FALSE(timestamps.empty());

  const fs::path raster_dir = out / kSampleLogId / "rasterize";
  const auto raster_record = read_record(raster_dir);
  ASSERT_TRUE(raster_record.has_value());
  EXPECT_EQ(raster_record->status, "ok");
  EXPECT_EQ(raster_record->summary.at("frames"), timestamps.size());
  for (const std::int64_t ts : timestamps) {
    const fs::path png = raster_dir / (std::to_string(ts) + ".map.png");
    EXPECT_EQ(png_size(png), std::make_pair(2001, 2001)) << png;
    EXPECT_EQ(png_size(raster_dir / "preview" / (std::to_string(ts) + ".map.png")), std::make_pair(400, 400));
  }

  const fs::path perturb_dir = out / kSampleLogId / "perturb";
  const auto record = read_record(perturb_dir);
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->status, "ok");
  EXPECT_EQ(record->summary.at("frames"), timestamps.size());
  std::map<std::string, int> ok_count;
  for (const std::int64_t ts : timestamps) {
    for (const ChangeType type : kAllVariants) {
      if (type == ChangeType::NoChange) continue;
      const std::string change(to_string(type));
      const std::string stem = std::to_string(ts) + "." + change;
      const json sidecar = json::parse(read_file(perturb_dir / (stem + ".json")));
      EXPECT_EQ(sidecar.at("format"), "tbvgen.perturbation/1");
      EXPECT_EQ(sidecar.at("log_id"), kSampleLogId);
      EXPECT_EQ(sidecar.at("timestamp_ns").get<std::int64_t>(), ts);
      EXPECT_EQ(sidecar.at("change_type"), change);
      EXPECT_EQ(sidecar.at("seed").get<std::string>().size(), 16u);
      for (const char* key :
           {"class_index", "attempts", "ego_xy", "entities", "parameters", "old", "new", "change_box"})
        EXPECT_TRUE(sidecar.contains(key)) << key;
      const bool ok = sidecar.at("status") == "ok";
      if (ok) {
        ++ok_count[change];
        EXPECT_TRUE(sidecar.at("reason").is_null());
        EXPECT_FALSE(sidecar.at("entities").empty());
        EXPECT_EQ(png_size(perturb_dir / (stem + ".map.png")), std::make_pair(2001, 2001)) << stem;
      } else {
        EXPECT_EQ(sidecar.at("status"), "impossible");
        EXPECT_FALSE(sidecar.at("reason").get<std::string>().empty());
        EXPECT_FALSE(fs::exists(perturb_dir / (stem + ".map.png"))) << stem;
      }
    }
    EXPECT_EQ(png_size(perturb_dir / "preview" / (std::to_string(ts) + ".contact.png")),
              std::make_pair(static_cast<int>(kChangeTypeCount) * 400, 400));
  }
  const json yields = json::parse(read_file(perturb_dir / "yields.json"));
  EXPECT_EQ(yields.at("format"), "tbvgen.perturb_yields/1");
  EXPECT_EQ(yields.at("frames"), timestamps.size());
  ASSERT_EQ(yields.at("change_types").size(), kChangeTypeCount);
  EXPECT_EQ(yields.at("change_types")[0].at("change_type"), "no_change");
  EXPECT_EQ(yields.at("change_types")[0].at("examples"), timestamps.size());
  for (const auto& row : yields.at("change_types")) {
    const std::string name = row.at("change_type");
    if (name == "no_change") continue;
    EXPECT_EQ(row.at("examples"), ok_count[name]) << name;
    EXPECT_EQ(record->summary.at(name), ok_count[name]) << name;
  }
}

TEST(MapStagesE2E, OutputsAreByteIdenticalAcrossRunsAndThreadCounts) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::ScratchDir scratch;
  const fs::path log = data / "av2_sensor" / kSampleLogId;
  run_map_stages(scratch / "a", log, "--threads 1");
  run_map_stages(scratch / "b", log, "--threads 2");
  for (const std::string stage : {"rasterize", "perturb"}) {
    const auto a = stage_files(scratch / "a" / kSampleLogId / stage);
    const auto b = stage_files(scratch / "b" / kSampleLogId / stage);
    EXPECT_GT(a.size(), 1u) << stage;
    ASSERT_EQ(a.size(), b.size()) << stage;
    for (const auto& [name, bytes] : a)
      EXPECT_TRUE(b.count(name) && b.at(name) == bytes) << stage << "/" << name;
  }
}

TEST(MapStagesE2E, AnnotationsWithoutThisLogWriteNoLabels) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::ScratchDir scratch;
  const fs::path log = data / "av2_sensor" / kSampleLogId;
  const fs::path annotations = data / "tbv_annotations" / "tbv_val_split_annotations.json";
  ASSERT_EQ(run_stage("ingest", scratch / "out", log).exit_code, 0);
  const auto result =
      run_stage("rasterize", scratch / "out", log, "--set labels.annotations=" + quoted(annotations));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const fs::path dir = scratch / "out" / kSampleLogId / "rasterize";
  // The AV2 sample log is not a TbV val log: no labels, but the annotation file is an input.
  EXPECT_FALSE(fs::exists(dir / "labels.json"));
  const auto record = read_record(dir);
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->summary.at("labels"), false);
  EXPECT_TRUE(std::any_of(record->inputs.begin(), record->inputs.end(),
                          [](const FileDigest& d) { return d.path == "tbv_val_split_annotations.json"; }));
}

TEST(MapStagesE2E, AnnotatedLogGetsFrameLabels) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::ScratchDir scratch;
  const fs::path log = data / "av2_sensor" / kSampleLogId;
  ASSERT_EQ(run_stage("ingest", scratch / "out", log).exit_code, 0);
  // A world-side new crosswalk a few metres from the ingest frame's ego position.
  const json shard = json::parse(read_file(scratch / "out" / kSampleLogId / "ingest" / "log.json"));
  const double x = shard.at("frames")[0].at("city_SE3_ego").at("tx").get<double>() + 3.0;
  const double y = shard.at("frames")[0].at("city_SE3_ego").at("ty").get<double>();
  const json polygon = {{x, y - 3}, {x + 3, y - 3}, {x + 3, y + 3}, {x, y + 3}};
  const json annotations = json::array({{{"log_id", kSampleLogId},
                                         {"events",
                                          {{{"change_type", "insert_crosswalk"},
                                            {"supercategory", "crosswalk_change"},
                                            {"polygon", polygon}}}}}});
  const fs::path file = scratch / "annotations.json";
  write_file_atomic(file, annotations.dump());
  const auto result =
      run_stage("rasterize", scratch / "out", log, "--set labels.annotations=" + quoted(file));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const json labels = json::parse(read_file(scratch / "out" / kSampleLogId / "rasterize" / "labels.json"));
  EXPECT_EQ(labels.at("log_id"), kSampleLogId);
  EXPECT_EQ(labels.at("rule"), "paper");
  const auto timestamps = frame_timestamps(scratch / "out");
  ASSERT_EQ(labels.at("frames").size(), timestamps.size());
  const json& frame = labels.at("frames")[0];
  EXPECT_EQ(frame.at("timestamp_ns").get<std::int64_t>(), timestamps[0]);
  EXPECT_EQ(frame.at("is_match"), false);
  // The map lacks the new crosswalk: map-side class delete_crosswalk (index 1), Table-1
  // category crosswalk_deletion (map side, docs/stages/labels.md).
  EXPECT_EQ(frame.at("category"), "crosswalk_deletion");
  EXPECT_EQ(frame.at("class_index"), 1);
}

}  // namespace
}  // namespace tbv
