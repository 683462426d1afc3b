// The names tbv-export writes must survive the reference's parsing (log id = everything before
// "_315", frames found by "_rgb"): what it cannot represent is refused, not mis-parsed.
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/files.h"
#include "corpus/corpus_export.h"
#include "test_support.h"

namespace tbv {
namespace {

constexpr std::int64_t kTs = 315966265259836000;

TEST(ReferenceNames, TbvIdsAndTimestampsAreRepresentable) {
  EXPECT_EQ(reference_name_problem("VvgE5LfOzIahbS266MFW7tP2al00LhQn__Autumn_2020", kTs), "");
  EXPECT_EQ(reference_name_problem("7fab2350-7eaf-3b7e-a39d-6937a4c1bede", kTs), "");
}

TEST(ReferenceNames, IdsAndTimestampsTheParsingWouldMangleAreRefused) {
  EXPECT_EQ(reference_name_problem("abc_315x", kTs),
            "log id 'abc_315x' contains '_315', which the reference's name parsing cannot represent");
  EXPECT_EQ(reference_name_problem("my_rgb_log", kTs),
            "log id 'my_rgb_log' contains '_rgb', which the reference's name parsing cannot represent");
  EXPECT_EQ(
      reference_name_problem("abc", 1'600'000'000'000'000'000),
      "timestamp 1600000000000000000 does not start with 315, which the reference's name parsing needs");
}

}  // namespace
}  // namespace tbv
