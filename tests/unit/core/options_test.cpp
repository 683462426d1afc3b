#include "core/options.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>
#include <string>
#include <vector>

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

// The plain Levenshtein distance, as a reference for the bounded search closest_option does.
std::size_t plain_edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j)
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
  return d[a.size()][b.size()];
}

TEST(Options, TheClosestKeyIsAtTheSmallestEditDistanceEvenForLongKeys) {
  std::vector<std::string> probes = {"x", "ortho", "perturb.fringe", "bev.half_extent", "shard.max_bytes"};
  for (const OptionSpec& spec : declared_options()) {
    probes.push_back(spec.key.substr(1));                 // a dropped letter
    probes.push_back(spec.key + "s");                     // an added one
    probes.push_back(spec.key + std::string(3000, 'z'));  // a pasted tail: only 80 characters count
  }
  for (const std::string& probe : probes) {
    const std::string compared = probe.substr(0, 80);
    std::size_t smallest = std::numeric_limits<std::size_t>::max();
    for (const OptionSpec& spec : declared_options())
      smallest = std::min(smallest, plain_edit_distance(compared, spec.key));
    EXPECT_EQ(plain_edit_distance(compared, closest_option(probe)), smallest) << probe.substr(0, 40);
  }
  EXPECT_EQ(closest_option("ortho.max_rang_m"), "ortho.max_range_m");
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
