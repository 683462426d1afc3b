// The negatives of the simulator's procedural town (the map of every procedural log, seed 23 as
// in `make bench-corpus`) redrawn only in their dirty rows over the positive equal their full
// renders, pixel for pixel, for every change type, at frame centres along all four arms and
// through the intersection (crosswalks, stop lines, bike lanes, curved boundaries); and so do
// they drawn in turn into one RowRedrawBuffer, as tbv-perturb draws them.
#include <gtest/gtest.h>

#include <iostream>
#include <map>

#include "perturb/frame_perturber.h"
#include "render/map_rasterizer.h"
#include "sim/procedural_town.h"

namespace tbv {
namespace {

TEST(TownPerturb, RowRenderedNegativesEqualFullRenders) {
  const sim::Town town = sim::build_procedural_town(sim::TownParams{}, 23);
  const MapIndex index(town.map);
  const PerturbOptions options;
  const MapRasterizer rasterizer;
  std::map<ChangeType, int> compared;
  std::int64_t ts = 315966000000000000;
  for (const sim::TownArm& arm : town.arms) {
    for (const double s : {0.0, 9.0, 18.0, 30.0, 45.0}) {
      const Eigen::Vector2d ego = arm.point(s, -1.8);  // in a lane beside the centre line
      SCOPED_TRACE(arm.name + " s=" + std::to_string(s));
      ts += 500000000;
      const LocalMap base = LocalMap::build(town.map, ego, perturb_local_map_options(20.0, options), &index);
      const BevCanvas canvas(ego);
      const cv::Mat positive = rasterizer.render(base, canvas);
      RowRedrawBuffer buffer(rasterizer, positive);  // tbv-perturb's way: one buffer, in turn
      for (const Perturbation& p : perturb_frame(base, options, "town-23", ts, "test-config-hash")) {
        if (!p.ok) continue;
        const cv::Range rows = dirty_rows(p, canvas);
        const cv::Mat full = rasterizer.render(p.map, canvas);
        const cv::Mat redrawn = rasterizer.render_rows(p.map, canvas, positive, rows);
        EXPECT_EQ(cv::norm(full, redrawn, cv::NORM_INF), 0.0) << to_string(p.type);
        EXPECT_EQ(cv::norm(full, buffer.draw(p.map, canvas, rows), cv::NORM_INF), 0.0) << to_string(p.type);
        EXPECT_GT(cv::norm(full, positive, cv::NORM_INF), 0.0) << to_string(p.type) << " changed no pixel";
        ++compared[p.type];
      }
    }
  }
  for (const ChangeType type : kSyntheticChanges) {
    std::cout << to_string(type) << ": " << compared[type] << " negatives compared\n";
    EXPECT_GT(compared[type], 0) << to_string(type);
  }
}

}  // namespace
}  // namespace tbv
