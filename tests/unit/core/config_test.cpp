#include "core/config.h"

#include <gtest/gtest.h>

#include "core/files.h"
#include "test_support.h"

namespace tbv {
namespace {

constexpr const char* kYaml = R"(
ingest:
  frame_spacing_m: 5.0
  warmup_casts: 10
  name: "007"
  cameras: [a, b]
  strict: true
bev:
  resolution_m_per_px: 0.02
)";

TEST(Config, TypedAccessByDottedKey) {
  const Config config = Config::from_yaml(kYaml, "test.yaml");
  EXPECT_DOUBLE_EQ(config.get<double>("ingest.frame_spacing_m"), 5.0);
  EXPECT_EQ(config.get<int>("ingest.warmup_casts"), 10);
  EXPECT_EQ(config.get<std::string>("ingest.name"), "007");  // quoted stays a string
  EXPECT_EQ(config.get<std::vector<std::string>>("ingest.cameras"), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(config.get<bool>("ingest.strict"));
  EXPECT_EQ(config.get_or<int>("ingest.absent", 3), 3);
}

TEST(Config, MissingKeyAndWrongTypeNameFileAndKey) {
  const Config config = Config::from_yaml(kYaml, "test.yaml");
  try {
    config.get<double>("ingest.nope");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "test.yaml: key 'ingest.nope' is missing");
  }
  try {
    config.get<double>("ingest.cameras");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("key 'ingest.cameras' has the wrong type"), std::string::npos);
  }
}

TEST(Config, MalformedYamlIsAnError) {
  EXPECT_THROW(Config::from_yaml("a: [1, 2", "bad.yaml"), Error);
  EXPECT_THROW(Config::from_yaml("- 1\n- 2\n", "list.yaml"), Error);
}

TEST(Config, SectionHashesChangeOnlyWithTheirSection) {
  Config a = Config::from_yaml(kYaml, "a");
  Config b = Config::from_yaml(kYaml, "b");
  EXPECT_EQ(a.hash_of({"ingest"}), b.hash_of({"ingest"}));
  b.set("bev.resolution_m_per_px", 0.05);
  EXPECT_EQ(a.hash_of({"ingest"}), b.hash_of({"ingest"}));
  EXPECT_NE(a.hash_of({"ingest", "bev"}), b.hash_of({"ingest", "bev"}));
  EXPECT_NE(a.hash(), b.hash());
}

TEST(Config, DefaultConfigLoadsAndHasEverySection) {
  const Config config = Config::load_file(testing::source_dir() / "configs" / "default.yaml");
  for (const char* section : {"ingest", "bev", "groundmesh", "ortho", "rasterize", "perturb", "shard"})
    EXPECT_TRUE(config.has(section)) << section;
  EXPECT_DOUBLE_EQ(config.get<double>("bev.resolution_m_per_px"), 0.02);
}

}  // namespace
}  // namespace tbv

namespace tbv {
namespace {

TEST(Config, BaseFileIsMergedSectionBySection) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "base.yaml", "a:\n  x: 1\n  y: 2\nb:\n  list: [1, 2]\n");
  write_file_atomic(dir / "child.yaml", "base: base.yaml\na:\n  y: 3\nb:\n  list: [9]\nc: true\n");
  const Config config = Config::load_file(dir / "child.yaml");
  EXPECT_EQ(config.get<int>("a.x"), 1);
  EXPECT_EQ(config.get<int>("a.y"), 3);
  EXPECT_EQ(config.get<std::vector<int>>("b.list"), std::vector<int>{9});
  EXPECT_TRUE(config.get<bool>("c"));
  EXPECT_FALSE(config.has("base"));
  EXPECT_EQ(config.origin(), (dir / "child.yaml").string());
}

TEST(Config, TestConfigIsDefaultPlusItsOverrides) {
  const Config def = Config::load_file(testing::source_dir() / "configs" / "default.yaml");
  const Config test = Config::load_file(testing::source_dir() / "configs" / "test.yaml");
  EXPECT_FALSE(test.get<bool>("ingest.require_camera_images"));
  EXPECT_EQ(def.hash_of({"rasterize", "perturb", "ortho"}), test.hash_of({"rasterize", "perturb", "ortho"}));
}

}  // namespace
}  // namespace tbv
