// tbv-changefreq on the simulated logs of the training corpus (scripts/sim-train-corpus.sh: a
// train log with a deleted crosswalk, a val log with an inserted crosswalk and a repainted line):
// visited tiles, changed tiles and the share against the simulator's truth — the poses it wrote,
// its truth.json city and its annotations.json events.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "core/files.h"
#include "log/calibration.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Tile = std::pair<std::int64_t, std::int64_t>;

Tile floor_tile(double x, double y) {
  return {static_cast<std::int64_t>(std::floor(x / 30.0)), static_cast<std::int64_t>(std::floor(y / 30.0))};
}

std::set<Tile> tiles_of(const json& list) {
  std::set<Tile> out;
  for (const auto& t : list) out.insert({t[0].get<std::int64_t>(), t[1].get<std::int64_t>()});
  return out;
}

TEST(ChangeFrequencySim, VisitedChangedAndShareMatchTheSimulatorTruth) {
  const char* dir = std::getenv("TBV_TRAIN_CORPUS_DIR");
  ASSERT_NE(dir, nullptr) << "TBV_TRAIN_CORPUS_DIR (set by CTest) names scripts/sim-train-corpus.sh's output";
  const fs::path root = dir;
  std::vector<fs::path> logs;
  for (const char* split : {"train", "val"})
    for (const auto& entry : fs::directory_iterator(root / "logs" / split))
      if (entry.is_directory() && entry.path().extension() != ".truth") logs.push_back(entry.path());
  ASSERT_EQ(logs.size(), 2u);

  // The truth: poses the simulator wrote, its city, its annotated events.
  std::map<std::string, std::set<Tile>> visited, changed;
  std::size_t events = 0;
  for (const auto& log : logs) {
    const json truth = json::parse(read_file(fs::path(log.string() + ".truth") / "truth.json"));
    const std::string city = truth["city"];
    const PoseTable poses = read_pose_table(log / "city_SE3_egovehicle.feather");  // outlives the loop
    for (const SE3& pose : poses.poses())
      visited[city].insert(floor_tile(pose.translation().x(), pose.translation().y()));
    const json annotations = json::parse(read_file(fs::path(log.string() + ".truth") / "annotations.json"));
    for (const auto& entry : annotations)
      for (const auto& event : entry["events"]) {
        ++events;
        if (event["supercategory"] == "crosswalk_change") {
          changed[city].insert(floor_tile(event["City Coords"][0], event["City Coords"][1]));
        } else {
          for (const auto& p : event["change_endpoints"])
            changed[city].insert(floor_tile(p["City Coords"][0], p["City Coords"][1]));
        }
      }
    EXPECT_EQ(truth["changes"].size(), annotations[0]["events"].size()) << log;
  }
  EXPECT_EQ(events, 3u);  // delete_crosswalk:1 on the train log; insert_crosswalk:1, repaint:1 on the val log

  const fs::path report = root / "changefreq.json";
  std::string command = testing::shell_quote(testing::binary_dir() / "bin" / "tbv-changefreq") +
                        " --annotations " + testing::shell_quote(root / "annotations.json") + " --json " +
                        testing::shell_quote(report);
  for (const auto& log : logs) command.append(" ").append(testing::shell_quote(log));
  const auto run = testing::run_command(command);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("visited+changed"), std::string::npos) << run.output;
  const json result = json::parse(read_file(report));

  ASSERT_EQ(visited.size(), 1u);  // both procedural logs are in one city
  for (const auto& [city, tiles] : visited) {
    SCOPED_TRACE(city);
    const json& c = result["cities"][city];
    EXPECT_EQ(tiles_of(c["visited"]), tiles);
    EXPECT_EQ(tiles_of(c["changed"]), changed[city]);
    std::size_t both = 0;
    for (const auto& t : tiles) both += changed[city].count(t);
    EXPECT_EQ(c["visited_changed_tiles"], both);
    EXPECT_DOUBLE_EQ(c["share"].get<double>(), static_cast<double>(both) / static_cast<double>(tiles.size()));
    EXPECT_EQ(c["logs"], 2);
    EXPECT_EQ(c["annotated_logs"], 2);
    EXPECT_GE(tiles.size(), 2u);  // the two drives cover more than one tile
    EXPECT_GE(both, 1u);          // the inserted crosswalk lies 8 m ahead of the ego, on the drive
  }
  for (const auto& log : logs) EXPECT_EQ(result["city_source"][log.filename().string()], "map");
}

}  // namespace
}  // namespace tbv
