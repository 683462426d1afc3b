// Pure sync and frame-selection logic with known answers.
#include <gtest/gtest.h>

#include <vector>

#include "log/frame_selection.h"
#include "log/sensor_sync.h"

namespace tbv {
namespace {

constexpr std::int64_t kL = 315966265259836000;  // a real sweep timestamp
constexpr std::int64_t kMs = 1'000'000;

TEST(NearestImage, PicksSmallestDtTieGoesToEarlierAndToleranceIsInclusive) {
  const std::vector<std::int64_t> images = {kL - 30 * kMs, kL - 10 * kMs, kL + 10 * kMs, kL + 40 * kMs};
  const auto tie = nearest_image(images, kL, 25 * kMs);
  ASSERT_TRUE(tie.has_value());
  EXPECT_EQ(tie->index, 1u);  // -10 ms and +10 ms tie: the earlier wins
  EXPECT_EQ(tie->dt_ns, -10 * kMs);
  const auto later = nearest_image(images, kL + 1, 25 * kMs);
  ASSERT_TRUE(later.has_value());
  EXPECT_EQ(later->index, 2u);
  EXPECT_EQ(later->timestamp_ns, kL + 10 * kMs);

  const std::vector<std::int64_t> one = {kL + 25 * kMs};
  EXPECT_TRUE(nearest_image(one, kL, 25 * kMs).has_value());       // exactly 25 ms: accepted
  EXPECT_FALSE(nearest_image(one, kL - 1, 25 * kMs).has_value());  // 25 ms + 1 ns: rejected
  EXPECT_FALSE(nearest_image({}, kL, 25 * kMs).has_value());
  const auto last = nearest_image(images, kL + 100 * kMs, 60 * kMs);
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->index, 3u);
  EXPECT_EQ(milliseconds_to_ns(25.0), 25 * kMs);
}

std::vector<SweepCandidate> along_x(const std::vector<double>& xs, const std::vector<bool>& usable = {}) {
  std::vector<SweepCandidate> out;
  for (std::size_t i = 0; i < xs.size(); ++i)
    out.push_back(SweepCandidate{kL + static_cast<std::int64_t>(i) * 100 * kMs, usable.empty() || usable[i],
                                 Eigen::Vector2d(xs[i], 0.0)});
  return out;
}

std::vector<std::size_t> frames_of(const std::vector<SweepCandidate>& sweeps, double spacing) {
  SweepSchedule s;
  s.is_frame = select_frames(sweeps, spacing);
  s.is_cast = s.is_frame;
  return s.frames();
}

TEST(FrameSelection, KeepsFirstUsableThenStrictlyMoreThanSpacing) {
  // 1 m per sweep: 5 m away is not enough (strict), 6 m is.
  const auto sweeps = along_x({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13});
  EXPECT_EQ(frames_of(sweeps, 5.0), (std::vector<std::size_t>{0, 6, 12}));
  // Distance is Euclidean in 2-D from the last KEPT frame.
  std::vector<SweepCandidate> diag = along_x({0, 0, 0});
  diag[1].xy = {3.0, 4.0};   // exactly 5 m: not kept
  diag[2].xy = {3.0, 4.01};  // just beyond
  EXPECT_EQ(frames_of(diag, 5.0), (std::vector<std::size_t>{0, 2}));
}

TEST(FrameSelection, SkipsUnusableSweeps) {
  const auto sweeps = along_x({0, 1, 2, 8, 9, 15, 16}, {false, true, true, false, true, false, true});
  // First usable is #1 (x=1); #3 (x=8) is unusable; #4 (x=9, 8 m) kept; #5 unusable; #6 (x=16, 7 m) kept.
  EXPECT_EQ(frames_of(sweeps, 5.0), (std::vector<std::size_t>{1, 4, 6}));
  EXPECT_TRUE(frames_of(along_x({0, 10}, {false, false}), 5.0).empty());
}

TEST(WarmupCasts, FollowTheReferenceLoop) {
  // 0.4 m per sweep, frames every > 5 m, 3 warm-up casts needing > 0.5 m of motion.
  std::vector<double> xs;
  for (int i = 0; i < 20; ++i) xs.push_back(100.0 + 0.4 * i);
  const auto sweeps = along_x(xs);
  const SweepSchedule s = schedule_sweeps(sweeps, FrameSelectionOptions{5.0, 3, 0.5});
  // Frame 0 at x=100 (cast #1, last cast = 100). Sweep 1 (0.4 m) too close; sweep 2 (0.8 m) cast #2;
  // sweep 3 (0.4 m from 100.8) no; sweep 4 (0.8 m) cast #3: warm-up over. Next frame: x > 105 -> sweep 13.
  EXPECT_EQ(s.frames(), (std::vector<std::size_t>{0, 13}));
  EXPECT_EQ(s.warmup_casts(), (std::vector<std::size_t>{2, 4}));
  for (std::size_t i = 0; i < sweeps.size(); ++i)
    EXPECT_EQ(s.is_cast[i], i == 0 || i == 2 || i == 4 || i == 13);
}

TEST(WarmupCasts, MeasureMotionFromTheLastCastAndSkipUnusableSweeps) {
  const auto sweeps = along_x({0.0, 0.3, 0.6, 1.2, 1.8}, {true, true, true, false, true});
  const SweepSchedule s = schedule_sweeps(sweeps, FrameSelectionOptions{5.0, 10, 0.5});
  EXPECT_EQ(s.frames(), (std::vector<std::size_t>{0}));
  EXPECT_EQ(s.warmup_casts(), (std::vector<std::size_t>{2, 4}));  // #1 too close, #3 unusable
}

TEST(WarmupCasts, ZeroWarmupCastsMeansOnlyFrames) {
  const auto sweeps = along_x({0, 1, 2, 3, 4, 5, 6});
  const SweepSchedule s = schedule_sweeps(sweeps, FrameSelectionOptions{5.0, 0, 0.5});
  EXPECT_EQ(s.is_cast, s.is_frame);
}

TEST(FrameSelection, RequiresTimeOrder) {
  auto sweeps = along_x({0, 1});
  sweeps[1].timestamp_ns = sweeps[0].timestamp_ns;
  EXPECT_THROW(select_frames(sweeps, 5.0), std::logic_error);
}

}  // namespace
}  // namespace tbv
