#include "core/stage_runner.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "test_support.h"

namespace tbv {
namespace {

// A stage that copies a file "input.txt" of the log into its output, failing when it is absent.
class CopyStage : public Stage {
 public:
  std::string name() const override { return "copy"; }
  std::string description() const override { return "Copies input.txt (test stage)."; }
  std::vector<std::string> config_sections() const override { return {"ingest"}; }
  StageOutcome run(const StageContext& context) override {
    const auto input = context.log_dir / "input.txt";
    const std::string text = read_file(input);
    if (text == "bad") fail(input.string(), "content is bad");
    write_file_atomic(context.staging_dir / "copy.txt", text);
    StageOutcome outcome;
    outcome.inputs.push_back(digest_file(input, context.log_dir));
    outcome.summary["chars"] = text.size();
    return outcome;
  }
};

class DownstreamStage : public CopyStage {
 public:
  std::string name() const override { return "down"; }
  std::vector<std::string> upstream_stages() const override { return {"copy"}; }
  StageOutcome run(const StageContext& context) override {
    write_file_atomic(context.staging_dir / "d.txt", read_file(context.stage_dir("copy") / "copy.txt"));
    return {};
  }
};

TEST(StageRunner, WritesOutputsAndRecordPerLog) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "logs/good/input.txt", "hello");
  write_file_atomic(dir / "logs/bad/input.txt", "bad");
  const std::string config = (testing::source_dir() / "configs/default.yaml").string();
  CopyStage stage;
  const int code = testing::run_stage(stage, {"--config", config, "--out", (dir / "out").string(), "-q",
                                              (dir / "logs/good").string(), (dir / "logs/bad").string()});
  EXPECT_EQ(code, 1);  // one log failed

  const auto good = read_record(dir / "out/good/copy");
  ASSERT_TRUE(good);
  EXPECT_TRUE(good->ok());
  EXPECT_EQ(good->stage, "copy");
  EXPECT_EQ(good->log_id, "good");
  ASSERT_EQ(good->outputs.size(), 1u);
  EXPECT_EQ(good->outputs[0].path, "copy.txt");
  EXPECT_EQ(good->outputs[0].sha256, sha256_hex("hello"));
  ASSERT_EQ(good->inputs.size(), 1u);
  EXPECT_EQ(good->inputs[0].path, "input.txt");
  EXPECT_EQ(good->summary["chars"], 5);
  EXPECT_EQ(read_file(dir / "out/good/copy/copy.txt"), "hello");

  const auto bad = read_record(dir / "out/bad/copy");
  ASSERT_TRUE(bad);
  EXPECT_FALSE(bad->ok());
  EXPECT_NE(bad->error.find("content is bad"), std::string::npos);
  EXPECT_TRUE(bad->outputs.empty());
  // No staging folders are left behind.
  for (const auto& entry : fs::directory_iterator(dir / "out/good"))
    EXPECT_EQ(entry.path().filename().string().front() != '.', true) << entry.path();
}

TEST(StageRunner, RerunReplacesOutputsAndIsByteIdentical) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "logs/a/input.txt", "v1");
  const std::string config = (testing::source_dir() / "configs/default.yaml").string();
  CopyStage stage;
  ASSERT_EQ(testing::run_stage(stage, {"--config", config, "--out", (dir / "out").string(), "-q",
                                       (dir / "logs/a").string()}),
            0);
  const std::string first = read_file(dir / "out/a/copy/record.json");
  ASSERT_EQ(testing::run_stage(stage, {"--config", config, "--out", (dir / "out").string(), "-q",
                                       (dir / "logs/a").string()}),
            0);
  EXPECT_EQ(read_file(dir / "out/a/copy/record.json"), first);
  // A config change in a section the stage reads changes the record's config hash.
  ASSERT_EQ(testing::run_stage(stage, {"--config", config, "--set", "ingest.frame_spacing_m=4", "--out",
                                       (dir / "out").string(), "-q", (dir / "logs/a").string()}),
            0);
  EXPECT_NE(read_file(dir / "out/a/copy/record.json"), first);
}

TEST(StageRunner, UpstreamMustHaveSucceeded) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "logs/a/input.txt", "v1");
  const std::string config = (testing::source_dir() / "configs/default.yaml").string();
  DownstreamStage down;
  EXPECT_EQ(testing::run_stage(
                down, {"--config", config, "--out", (dir / "out").string(), "-q", (dir / "logs/a").string()}),
            1);
  const auto record = read_record(dir / "out/a/down");
  ASSERT_TRUE(record);
  EXPECT_NE(record->error.find("stage 'copy' has not run"), std::string::npos);
  CopyStage copy;
  ASSERT_EQ(testing::run_stage(
                copy, {"--config", config, "--out", (dir / "out").string(), "-q", (dir / "logs/a").string()}),
            0);
  ASSERT_EQ(testing::run_stage(
                down, {"--config", config, "--out", (dir / "out").string(), "-q", (dir / "logs/a").string()}),
            0);
  const auto ok = read_record(dir / "out/a/down");
  ASSERT_TRUE(ok && ok->ok());
  ASSERT_EQ(ok->inputs.size(), 1u);
  EXPECT_EQ(ok->inputs[0].path, "copy/record.json");
}

TEST(StageRunner, InvalidLogIdNeverWritesOutsideTheOutputRoot) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "logs/x y/input.txt", "v1");
  const std::string config = (testing::source_dir() / "configs/default.yaml").string();
  CopyStage stage;
  EXPECT_EQ(testing::run_stage(stage, {"--config", config, "--out", (dir / "out").string(), "-q",
                                       (dir / "logs/x y").string()}),
            1);
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(StageRunner, UsageErrorsExitWith2) {
  CopyStage stage;
  EXPECT_EQ(testing::run_stage(stage, {"--no-such-option"}), 2);
  EXPECT_EQ(testing::run_stage(stage, {"--config", "/nonexistent/config.yaml", "--out", "x", "y"}), 2);
}

}  // namespace
}  // namespace tbv
