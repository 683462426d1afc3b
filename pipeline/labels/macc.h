#pragma once
// The TbV metric (docs/method.md §9.5): two classes, changed (is_match = false) and unchanged
// (is_match = true); the accuracy of each class is the fraction of its frames predicted
// correctly over the whole split; mAcc is their mean (equivalently the mean of the diagonal of
// the column-normalised confusion matrix). A class with no frames has an undefined accuracy:
// it is NaN, and mAcc is then NaN too (never a division by zero, never silently 0 or 1).
#include <array>
#include <cstdint>
#include <span>
#include <utility>

namespace tbv {

/// Index 0 = changed (is_match false), 1 = unchanged (is_match true).
inline constexpr int kChangedClass = 0;
inline constexpr int kUnchangedClass = 1;

struct MaccResult {
  /// confusion[true class][predicted class], classes as above.
  std::array<std::array<std::int64_t, 2>, 2> confusion{};
  std::int64_t frames(int true_class) const { return confusion[true_class][0] + confusion[true_class][1]; }
  std::int64_t correct(int true_class) const { return confusion[true_class][true_class]; }
  /// correct / frames, NaN when the class has no frames.
  double accuracy(int true_class) const;
  double accuracy_changed() const { return accuracy(kChangedClass); }
  double accuracy_unchanged() const { return accuracy(kUnchangedClass); }
  /// Mean of the two accuracies; NaN when either class has no frames.
  double macc() const;
};

/// Adds one frame to a running result (for streaming use).
void accumulate(MaccResult& result, bool true_is_match, bool predicted_is_match);

/// From (true is_match, predicted is_match) pairs.
MaccResult compute_macc(std::span<const std::pair<bool, bool>> true_and_predicted);

}  // namespace tbv
