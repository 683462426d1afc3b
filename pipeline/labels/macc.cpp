#include "labels/macc.h"

#include <limits>

namespace tbv {

double MaccResult::accuracy(int true_class) const {
  const std::int64_t n = frames(true_class);
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(correct(true_class)) / static_cast<double>(n);
}

double MaccResult::macc() const {
  return 0.5 * (accuracy_changed() + accuracy_unchanged());
}

void accumulate(MaccResult& result, bool true_is_match, bool predicted_is_match) {
  const int t = true_is_match ? kUnchangedClass : kChangedClass;
  const int p = predicted_is_match ? kUnchangedClass : kChangedClass;
  ++result.confusion[t][p];
}

MaccResult compute_macc(std::span<const std::pair<bool, bool>> true_and_predicted) {
  MaccResult result;
  for (const auto& [truth, predicted] : true_and_predicted) accumulate(result, truth, predicted);
  return result;
}

}  // namespace tbv
