#include "core/log_id.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace tbv {
namespace {

TEST(LogId, AcceptsAv2AndTbvIds) {
  EXPECT_TRUE(is_valid_log_id("7fab2350-7eaf-3b7e-a39d-6937a4c1bede"));
  EXPECT_TRUE(is_valid_log_id("VvgE5LfOzIahbS266MFW7tP2al00LhQn__Autumn_2020"));
  EXPECT_TRUE(is_valid_log_id("gs1B8ZCv7DMi8cMt5aN5rSYjQidJXvGP__2020-07-21-Z1F0076"));
}

TEST(LogId, RejectsAnythingThatCouldEscapeTheOutputRoot) {
  for (const char* bad : {"", ".", "..", "../x", "a/b", "a\\b", ".hidden", "x y", "a\nb"})
    EXPECT_FALSE(is_valid_log_id(bad)) << bad;
  EXPECT_THROW(require_valid_log_id("../../etc"), Error);
}

}  // namespace
}  // namespace tbv
