#include "core/viewpoint.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace tbv {
namespace {

TEST(Viewpoint, DefaultsToBothAndReadsEachValue) {
  EXPECT_EQ(viewpoint_of(Config::from_yaml("ingest: {}", "a.yaml")), Viewpoint::Both);
  EXPECT_EQ(viewpoint_of(Config::from_yaml("viewpoint: bev", "a.yaml")), Viewpoint::Bev);
  EXPECT_EQ(viewpoint_of(Config::from_yaml("viewpoint: egoview", "a.yaml")), Viewpoint::EgoView);
  EXPECT_EQ(viewpoint_of(Config::from_yaml("viewpoint: both", "a.yaml")), Viewpoint::Both);
}

TEST(Viewpoint, EachViewIncludesItsChain) {
  EXPECT_TRUE(includes_bev(Viewpoint::Bev));
  EXPECT_FALSE(includes_egoview(Viewpoint::Bev));
  EXPECT_FALSE(includes_bev(Viewpoint::EgoView));
  EXPECT_TRUE(includes_egoview(Viewpoint::EgoView));
  EXPECT_TRUE(includes_bev(Viewpoint::Both) && includes_egoview(Viewpoint::Both));
  EXPECT_EQ(to_string(Viewpoint::EgoView), "egoview");
}

TEST(Viewpoint, AnUnknownValueNamesTheConfig) {
  try {
    viewpoint_of(Config::from_yaml("viewpoint: sideways", "my.yaml"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("my.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sideways"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tbv
