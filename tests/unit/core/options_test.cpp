#include "core/options.h"

#include <gtest/gtest.h>

#include <set>

#include "core/config.h"
#include "core/error.h"
#include "test_support.h"

namespace tbv {
namespace {
using testing::binary_dir;
using testing::source_dir;

void collect_leaves(const nlohmann::json& node, const std::string& prefix,
                    std::map<std::string, nlohmann::json>& out) {
  for (const auto& [name, value] : node.items()) {
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (value.is_object())
      collect_leaves(value, key, out);
    else
      out[key] = value;
  }
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Options, DefaultYamlDocumentsExactlyTheDeclaredKeysWithTheirDefaults) {
  const Config config = Config::load_file(source_dir() / "configs" / "default.yaml");
  std::map<std::string, nlohmann::json> documented;
  collect_leaves(config.json(), "", documented);
  std::set<std::string> declared;
  for (const OptionSpec& spec : declared_options()) {
    EXPECT_TRUE(declared.insert(spec.key).second) << spec.key << " is declared twice";
    ASSERT_TRUE(documented.count(spec.key)) << spec.key << " is declared but not in configs/default.yaml";
    EXPECT_EQ(documented.at(spec.key), spec.default_value) << spec.key;
    EXPECT_EQ(spec.problem_with(spec.default_value), "") << spec.key << ": the default fails its own check";
    EXPECT_FALSE(spec.help.empty()) << spec.key;
  }
  for (const auto& [key, value] : documented)
    EXPECT_TRUE(declared.count(key)) << key << " is in configs/default.yaml but not declared";
  EXPECT_NO_THROW(validate_config(config));
}

TEST(Options, EveryShippedConfigValidates) {
  for (const char* name : {"test.yaml", "demo.yaml", "reference.yaml"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(validate_config(Config::load_file(source_dir() / "configs" / name)));
  }
}

TEST(Options, AnUnknownKeyNamesTheFileTheKeyAndTheClosestDeclaredKey) {
  const Config typo = Config::from_yaml("perturb:\n  fringe: 12\n", "my.yaml");
  EXPECT_EQ(error_of([&] { validate_config(typo); }),
            "my.yaml: unknown key 'perturb.fringe' (the closest declared key is 'perturb.fringe_m')");
  const Config section = Config::from_yaml("ortoh:\n  jpeg_quality: 90\n", "my.yaml");
  EXPECT_EQ(error_of([&] { validate_config(section); }),
            "my.yaml: unknown key 'ortoh.jpeg_quality' (the closest declared key is 'ortho.jpeg_quality')");
  EXPECT_EQ(
      error_of([] { validate_assignment("ingest.frame_spacing", 4); }),
      "--set: unknown key 'ingest.frame_spacing' (the closest declared key is 'ingest.frame_spacing_m')");
  EXPECT_EQ(closest_option("viewpiont"), "viewpoint");
}

TEST(Options, ValuesAreCheckedAgainstTheirDeclaration) {
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("ortho:\n  jpeg_quality: 0\n", "c.yaml")); }),
            "c.yaml: key 'ortho.jpeg_quality' must be an integer in 1..100, got 0");
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("ortho:\n  jpeg_quality: 9.5\n", "c.yaml")); }),
            "c.yaml: key 'ortho.jpeg_quality' must be an integer in 1..100, got 9.5");
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("bev:\n  half_extent_m: 0\n", "c.yaml")); }),
            "c.yaml: key 'bev.half_extent_m' must be a number > 0, got 0");
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("ortho:\n  fill: holes\n", "c.yaml")); }),
            "c.yaml: key 'ortho.fill' must be closing or linear_triangulation, got \"holes\"");
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("ortho:\n  max_range_m: far\n", "c.yaml")); }),
            "c.yaml: key 'ortho.max_range_m' must be crop, none or a number > 0, got \"far\"");
  EXPECT_EQ(error_of([] { validate_config(Config::from_yaml("ortho: 3\n", "c.yaml")); }),
            "c.yaml: 'ortho' is a section and must be a mapping of keys");
  EXPECT_NO_THROW(validate_config(Config::from_yaml("ortho:\n  max_range_m: 40\n", "c.yaml")));
  EXPECT_NO_THROW(validate_config(Config::from_yaml("ortho:\n  max_range_m: none\nperturb:\n", "c.yaml")));
  EXPECT_EQ(error_of([] { validate_assignment("ortho.ground_filter", "yes"); }),
            "--set: key 'ortho.ground_filter' must be true or false, got \"yes\"");
}

TEST(Options, ReadersTakeTheDeclaredDefaultAndCheckWhatIsSet) {
  Config config;
  EXPECT_EQ(config.option<int>("ortho.jpeg_quality"), 90);
  EXPECT_EQ(option_default<int>("ortho.jpeg_quality"), 90);
  config.set("ortho.jpeg_quality", 75);
  EXPECT_EQ(config.option<int>("ortho.jpeg_quality"), 75);
  config.set("ortho.jpeg_quality", 101);
  EXPECT_EQ(error_of([&] { (void)config.option<int>("ortho.jpeg_quality"); }),
            "key 'ortho.jpeg_quality' must be an integer in 1..100, got 101");
  EXPECT_THROW((void)config.option<int>("ortho.not_declared"), std::logic_error);
}

TEST(Options, PrintOptionsListsTheSectionsAsked) {
  const std::string text = describe_options({"bev"});
  EXPECT_EQ(text,
            "bev.resolution_m_per_px\n    a number > 0; default 0.02; BEV canvas resolution\n"
            "bev.half_extent_m\n    a number > 0; default 20.0; BEV canvas half side\n");
}

}  // namespace
}  // namespace tbv
