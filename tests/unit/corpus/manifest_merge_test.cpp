// The corpus manifest as a merge of per-log shard records (corpus/corpus_manifest.h).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "core/files.h"
#include "corpus/corpus_manifest.h"
#include "corpus/corpus_shards.h"
#include "synthetic_shard_records.h"
#include "test_support.h"

namespace tbv {
namespace {

using nlohmann::json;
using testing::ScratchDir;
using testing::write_synthetic_shard_record;

const ManifestOptions kOptions{"corpus-hash", "shard-hash", Viewpoint::Both};

ino_t inode_of(const fs::path& path) {
  struct stat st {};
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return st.st_ino;
}

TEST(ShardNames, OneLogsShardsAndNoOtherLogs) {
  EXPECT_EQ(shard_file_name("abc", 0), "abc-000.tar");
  EXPECT_EQ(shard_file_name("abc", 12), "abc-012.tar");
  EXPECT_EQ(shard_file_name("abc", 1234), "abc-1234.tar");
  EXPECT_TRUE(is_shard_of_log("abc-000.tar", "abc"));
  EXPECT_TRUE(is_shard_of_log("abc-1234.tar", "abc"));
  // The shards of log "abc-001" are not shards of log "abc", nor the reverse.
  EXPECT_FALSE(is_shard_of_log("abc-001-000.tar", "abc"));
  EXPECT_FALSE(is_shard_of_log("abc-000.tar", "abc-001"));
  EXPECT_FALSE(is_shard_of_log("abc-00.tar", "abc"));
  EXPECT_FALSE(is_shard_of_log("abc-000.tar.tmp-1-0", "abc"));
  EXPECT_FALSE(is_shard_of_log("xabc-000.tar", "abc"));
}

TEST(ManifestMerge, SumsTheLogRecordsListsEveryShardAndTheFailedLogs) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_b", "shard-hash", 10, 2, 5000);
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 4, 1, 3000, "", "val");
  write_synthetic_shard_record(out.path(), "log_c", "shard-hash", 0, 0, 0,
                               "ingest/record.json: truncated file");
  const ManifestResult result =
      merge_corpus_manifest({"log_c", "log_b", "log_a", "log_d"}, out.path(), kOptions);
  const json& m = result.manifest;
  EXPECT_EQ(m["format"], "tbvgen.corpus_manifest/3");
  EXPECT_EQ(m["config_hash"], "corpus-hash");
  ASSERT_EQ(m["shards"].size(), 3u);  // log order, then shard order
  EXPECT_EQ(m["shards"][0]["name"], "log_a-000.tar");
  EXPECT_EQ(m["shards"][1]["name"], "log_b-000.tar");
  EXPECT_EQ(m["shards"][2]["name"], "log_b-001.tar");
  EXPECT_EQ(m["shards"][2]["log_id"], "log_b");
  EXPECT_EQ(m["shards"][2]["bytes"], 5000);
  ASSERT_EQ(m["failed_logs"].size(), 2u);
  EXPECT_EQ(m["failed_logs"][0]["log_id"], "log_c");
  EXPECT_EQ(m["failed_logs"][0]["error"], "ingest/record.json: truncated file");
  EXPECT_EQ(m["failed_logs"][1]["log_id"], "log_d");
  EXPECT_NE(m["failed_logs"][1]["error"].get<std::string>().find("has not run"), std::string::npos);
  const json& counts = m["counts"];
  EXPECT_EQ(counts["logs_ok"], 2);
  EXPECT_EQ(counts["logs_failed"], 2);
  EXPECT_EQ(counts["frames"], 14);
  EXPECT_EQ(counts["samples"], 28);
  EXPECT_EQ(counts["examples"], 2 * 14 + 6);
  EXPECT_EQ(counts["frames_per_split"]["val"], 4);
  EXPECT_EQ(counts["frames_per_split"]["train"], 10);
  EXPECT_EQ(counts["examples_per_split"]["train"], 23);
  EXPECT_EQ(counts["views"]["bev"]["examples_per_variant"]["delete_crosswalk"], 4);
  EXPECT_EQ(counts["examples_per_variant"]["delete_crosswalk"], 6);  // both views
  EXPECT_EQ(counts["examples_per_variant"]["no_change"], 28);
  EXPECT_EQ(m["yields"]["bev"]["frames"], 14);
  EXPECT_EQ(m["yields"]["egoview"]["per_log"]["log_b"]["variants"]["delete_crosswalk"], 1);
  EXPECT_EQ(m["logs"][0]["log_id"], "log_a");
  EXPECT_EQ(m["logs"][0]["split"], "val");
  EXPECT_EQ(m["logs"][2]["status"], "failed");
  EXPECT_EQ(json::parse(read_file(out / "manifest.json")), m);
}

TEST(ManifestMerge, PerLogFieldsPassThroughToTheManifest) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 3);
  const fs::path path = log_shard_record_path(out.path(), "log_a");
  json doc = json::parse(read_file(path));
  doc["log"]["split_source"] = "official";
  write_file_atomic(path, doc.dump());
  const ManifestResult result = merge_corpus_manifest({"log_a"}, out.path(), kOptions);
  EXPECT_EQ(result.manifest["logs"][0]["split_source"], "official");
}

TEST(BadImagesEntry, CountsEachStageListsAFewAndSkipsStagesWithoutTheCount) {
  json listed = json::array();
  for (int i = 0; i < 12; ++i)
    listed.push_back({{"path", "sensors/cameras/ring_front_center/" + std::to_string(100 + i) + ".jpg"},
                      {"error", "corrupt JPEG data"}});
  const json ortho = {{"images_bad", 12}, {"bad_images", listed}, {"casts", 4}};
  const json ego = {{"images_bad", 3}, {"bad_images", json::array({listed[0], listed[1], listed[2]})}};
  const json entry = bad_images_entry({{"ortho", ortho}, {"egoview", ego}, {"rasterize", {{"frames", 4}}}});
  EXPECT_EQ(entry["skipped"], 15);
  ASSERT_EQ(entry["stages"].size(), 2u);
  EXPECT_EQ(entry["stages"]["ortho"]["images"], 12);
  ASSERT_EQ(entry["stages"]["ortho"]["listed"].size(), kBadImagesListedPerStage);
  EXPECT_EQ(entry["stages"]["ortho"]["listed"][9]["path"], "sensors/cameras/ring_front_center/109.jpg");
  EXPECT_EQ(entry["stages"]["ortho"]["listed"][9]["error"], "corrupt JPEG data");
  EXPECT_EQ(entry["stages"]["egoview"]["images"], 3);
  EXPECT_EQ(entry["stages"]["egoview"]["listed"].size(), 3u);
  const json none = bad_images_entry({});
  EXPECT_EQ(none, json({{"skipped", 0}, {"stages", json::object()}}));
}

TEST(ManifestMerge, BadImageCountsPassThroughPerLogAndAreSummedForTheCorpus) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 3);
  write_synthetic_shard_record(out.path(), "log_b", "shard-hash", 3);
  write_synthetic_shard_record(out.path(), "log_c", "shard-hash", 3);
  const json bad_a = bad_images_entry(
      {{"ortho",
        {{"images_bad", 4}, {"bad_images", json::array({{{"path", "a.jpg"}, {"error", "truncated"}}})}}},
       {"egoview", {{"images_bad", 1}, {"bad_images", json::array()}}}});
  const json bad_b = bad_images_entry({{"ortho", {{"images_bad", 2}, {"bad_images", json::array()}}}});
  for (const auto& [log_id, bad] : {std::pair{"log_a", bad_a}, std::pair{"log_b", bad_b}}) {
    const fs::path path = log_shard_record_path(out.path(), log_id);
    json doc = json::parse(read_file(path));
    doc["log"]["bad_images"] = bad;
    write_file_atomic(path, doc.dump());
  }
  // log_c's record has no "bad_images" (a record of before the field): it counts as none.
  const ManifestResult result = merge_corpus_manifest({"log_a", "log_b", "log_c"}, out.path(), kOptions);
  const json& m = result.manifest;
  EXPECT_EQ(m["logs"][0]["bad_images"]["skipped"], 5);
  EXPECT_EQ(m["logs"][0]["bad_images"]["stages"]["ortho"]["listed"][0]["path"], "a.jpg");
  EXPECT_EQ(m["logs"][1]["bad_images"]["stages"]["ortho"]["images"], 2);
  EXPECT_EQ(m["counts"]["bad_images"],
            json({{"skipped", 7}, {"logs", 2}, {"per_stage", {{"egoview", 1}, {"ortho", 6}}}}));
  EXPECT_NE(corpus_summary(result).find("bad camera images left out (images.bad_image: skip): 7 in 2 log(s)"),
            std::string::npos);
}

TEST(ManifestMerge, AShardOfTheWrongSizeOrAnotherConfigFailsItsLogOnly) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 3, 1, 4000);
  write_synthetic_shard_record(out.path(), "log_b", "shard-hash", 3, 1, 4000);
  write_synthetic_shard_record(out.path(), "log_c", "another-hash", 3, 1, 4000);
  fs::resize_file(out / "shards/log_b-000.tar", 3999);
  const ManifestResult result = merge_corpus_manifest({"log_a", "log_b", "log_c"}, out.path(), kOptions);
  ASSERT_EQ(result.logs_ok, 1u);
  ASSERT_EQ(result.manifest["failed_logs"].size(), 2u);
  EXPECT_NE(result.manifest["failed_logs"][0]["error"].get<std::string>().find(
                "log_b-000.tar: missing, or not the size"),
            std::string::npos);
  EXPECT_NE(result.manifest["failed_logs"][1]["error"].get<std::string>().find("another configuration"),
            std::string::npos);
  // Only listed shards stay: the shards of the failed logs are deleted.
  EXPECT_TRUE(fs::exists(out / "shards/log_a-000.tar"));
  EXPECT_FALSE(fs::exists(out / "shards/log_b-000.tar"));
  EXPECT_FALSE(fs::exists(out / "shards/log_c-000.tar"));
}

TEST(ManifestMerge, ARemovedLogsShardsAreDeletedAndTheOthersKeepTheirInodes) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 3, 1, 4000);
  write_synthetic_shard_record(out.path(), "log_b", "shard-hash", 3, 2, 4000);
  merge_corpus_manifest({"log_a", "log_b"}, out.path(), kOptions);
  const ino_t shard_inode = inode_of(out / "shards/log_a-000.tar");
  std::ofstream(out / "shards/.log_b-001.tar.tmp-99-0").put('x');  // a killed run's leftover
  const ManifestResult result = merge_corpus_manifest({"log_a"}, out.path(), kOptions);
  EXPECT_TRUE(result.written);
  EXPECT_EQ(result.unlisted_shards_removed, 3u);
  EXPECT_FALSE(fs::exists(out / "shards/log_b-000.tar"));
  EXPECT_FALSE(fs::exists(out / "shards/log_b-001.tar"));
  EXPECT_FALSE(fs::exists(out / "shards/.log_b-001.tar.tmp-99-0"));
  EXPECT_EQ(inode_of(out / "shards/log_a-000.tar"), shard_inode);
}

TEST(ManifestMerge, AnUnchangedManifestIsNotRewritten) {
  ScratchDir out;
  write_synthetic_shard_record(out.path(), "log_a", "shard-hash", 3);
  EXPECT_TRUE(merge_corpus_manifest({"log_a"}, out.path(), kOptions).written);
  const ino_t inode = inode_of(out / "manifest.json");
  const ManifestResult again = merge_corpus_manifest({"log_a"}, out.path(), kOptions);
  EXPECT_FALSE(again.written);
  EXPECT_EQ(inode_of(out / "manifest.json"), inode);
}

}  // namespace
}  // namespace tbv
