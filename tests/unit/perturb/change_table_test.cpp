// The change-type table (TBV_SYNTHETIC_CHANGES, map/change_type.h) against everything expanded
// from it and the lists kept outside C++.
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "perturb/perturbations.h"
#include "test_support.h"

namespace tbv {
namespace {

std::vector<std::string> words(std::string_view text) {
  std::istringstream in{std::string(text)};
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// The quoted strings of the tuple `name = (...)` in a Python file.
std::vector<std::string> python_tuple(const std::string& source, const std::string& name) {
  const std::size_t start = source.find(name + " = (");
  if (start == std::string::npos) return {};
  const std::size_t end = source.find(')', start);
  const std::string body = source.substr(start, end - start);
  std::vector<std::string> out;
  const std::regex quoted("\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), quoted); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

TEST(ChangeTable, ClassIndicesAreTheRowPositions) {
  ASSERT_EQ(kChangeTypes.size(), kChangeTypeCount);
  ASSERT_EQ(kAllVariants.size(), kChangeTypeCount);
  EXPECT_EQ(kChangeTypes[0].type, ChangeType::NoChange);
  for (std::size_t i = 0; i < kChangeTypeCount; ++i) {
    EXPECT_EQ(kChangeTypes[i].class_index, static_cast<int>(i)) << kChangeTypes[i].name;
    EXPECT_EQ(class_index(kChangeTypes[i].type), static_cast<int>(i)) << kChangeTypes[i].name;
    EXPECT_EQ(kAllVariants[i], kChangeTypes[i].type) << kChangeTypes[i].name;
  }
}

TEST(ChangeTable, EveryTypeAndNameAppearsOnce) {
  std::set<ChangeType> types;
  std::set<std::string_view> names;
  for (const ChangeTypeInfo& info : kChangeTypes) {
    EXPECT_TRUE(types.insert(info.type).second) << info.name;
    EXPECT_TRUE(names.insert(info.name).second) << info.name;
  }
  EXPECT_EQ(types.size(), kChangeTypeCount);
}

TEST(ChangeTable, NamesRoundTrip) {
  for (const ChangeTypeInfo& info : kChangeTypes) {
    EXPECT_EQ(to_string(info.type), info.name);
    EXPECT_EQ(parse_change_type(info.name), info.type) << info.name;
    // The reference's folder names: lower-case words joined by '_'.
    EXPECT_TRUE(std::regex_match(std::string(info.name), std::regex("[a-z]+(_[a-z]+)*"))) << info.name;
  }
  EXPECT_EQ(parse_change_type("unknown"), std::nullopt);
  EXPECT_EQ(to_string(static_cast<ChangeType>(kChangeTypeCount)), "unknown");
}

TEST(ChangeTable, SyntheticChangesAreEveryTypeButNoChangeInOrder) {
  ASSERT_EQ(kSyntheticChangeTable.size(), kSyntheticChangeCount);
  ASSERT_EQ(kSyntheticChanges.size(), kSyntheticChangeCount);
  for (std::size_t i = 0; i < kSyntheticChangeCount; ++i) {
    const SyntheticChange& row = kSyntheticChangeTable[i];
    EXPECT_EQ(row.type, kChangeTypes[i + 1].type);
    EXPECT_EQ(kSyntheticChanges[i], row.type);
    EXPECT_NE(row.apply, nullptr) << to_string(row.type);
    EXPECT_EQ(&synthetic_change(row.type), &row);
  }
  EXPECT_THROW(synthetic_change(ChangeType::NoChange), Error);
  EXPECT_THROW(apply_change(ChangeType::NoChange, LocalMap{}, PerturbOptions{}, 1), Error);
}

TEST(ChangeTable, KnobsAreDocumentedPerturbKeys) {
  const std::string config = read_file(testing::source_dir() / "configs" / "default.yaml");
  const std::size_t section = config.find("\nperturb:\n");
  ASSERT_NE(section, std::string::npos);
  const std::size_t next = config.find("\n\n", section + 1);  // sections are separated by blank lines
  const std::string perturb =
      config.substr(section, next == std::string::npos ? std::string::npos : next - section);
  for (const SyntheticChange& row : kSyntheticChangeTable) {
    for (const std::string& knob : words(row.knobs)) {
      ASSERT_EQ(knob.rfind("perturb.", 0), 0u) << to_string(row.type) << ": " << knob;
      const std::string key = knob.substr(std::string("perturb.").size());
      EXPECT_NE(perturb.find("\n  " + key + ":"), std::string::npos)
          << to_string(row.type) << ": " << knob << " is not in configs/default.yaml's perturb section";
    }
  }
}

TEST(ChangeTable, ThePythonReaderHasTheSameVariants) {
  const std::string source = read_file(testing::source_dir() / "python" / "tbvgen" / "corpus.py");
  std::vector<std::string> names;
  for (const ChangeTypeInfo& info : kChangeTypes) names.emplace_back(info.name);
  EXPECT_EQ(python_tuple(source, "VARIANTS"), names) << "python/tbvgen/corpus.py VARIANTS";
}

}  // namespace
}  // namespace tbv
