#include "corpus/stage_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "core/files.h"
#include "core/options.h"
#include "corpus/corpus_manifest.h"
#include "corpus/corpus_shards.h"
#include "test_support.h"

namespace tbv {
namespace {
using testing::binary_dir;
using testing::source_dir;

std::vector<std::string> names() {
  std::vector<std::string> out;
  for (const auto& stage : log_stages()) out.push_back(stage->name());
  return out;
}

TEST(StageGraph, EveryUpstreamIsAnEarlierStage) {
  std::set<std::string> earlier;
  for (const auto& stage : log_stages()) {
    for (const auto& upstream : stage->upstream_stages())
      EXPECT_TRUE(earlier.count(upstream)) << stage->name();
    for (const auto& upstream : stage->optional_upstream_stages())
      EXPECT_TRUE(earlier.count(upstream)) << stage->name();
    EXPECT_TRUE(earlier.insert(stage->name()).second) << stage->name() << " is listed twice";
  }
  EXPECT_EQ(names(), (std::vector<std::string>{"ingest", "groundmesh", "ortho", "rasterize", "perturb",
                                               "egoview", "shard"}));
  EXPECT_EQ(terminal_stages(), std::vector<std::string>{"shard"});
  EXPECT_EQ(all_upstreams_of("ortho"), (std::vector<std::string>{"ingest", "groundmesh"}));
}

TEST(StageGraph, TheShardStageRequiresExactlyTheStagesTheViewpointNeeds) {
  for (const Viewpoint viewpoint : {Viewpoint::Bev, Viewpoint::EgoView, Viewpoint::Both}) {
    ShardOptions options;
    options.viewpoint = viewpoint;
    std::vector<std::string> expected;
    for (const auto& name : all_upstreams_of("shard"))
      for (const auto& stage : log_stages())
        if (stage->name() == name && stage->needed_for(viewpoint)) expected.push_back(name);
    EXPECT_EQ(options.required_stages(), expected) << to_string(viewpoint);
  }
}

TEST(StageGraph, TheCorpusHashCoversTheConfigSectionsOfEveryStage) {
  std::vector<std::string> corpus = corpus_config_sections();
  std::sort(corpus.begin(), corpus.end());
  EXPECT_EQ(corpus, all_config_sections());
  // Each section a stage reads holds declared options (core/option_table.cpp).
  for (const auto& section : all_config_sections())
    EXPECT_FALSE(describe_options({section}).empty()) << section << " has no declared option";
}

TEST(StageGraph, TheBuildsMakefileFragmentIsTheOneTheDeclarationsGive) {
  const fs::path generated = binary_dir() / "stage_graph.mk";
  ASSERT_TRUE(fs::exists(generated)) << generated << " (the build writes it)";
  EXPECT_EQ(read_file(generated), stage_graph_makefile());
  const std::string fragment = stage_graph_makefile();
  EXPECT_NE(fragment.find("\nupstream_ortho := ingest groundmesh\n"), std::string::npos) << fragment;
  EXPECT_NE(fragment.find("\nupstream_shard := ?ortho ?rasterize ?perturb ?egoview\n"), std::string::npos);
  EXPECT_NE(fragment.find("\nTERMINAL_STAGES := shard\n"), std::string::npos);
}

}  // namespace
}  // namespace tbv
