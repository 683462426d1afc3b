#include "core/error.h"
#include "perturb/perturbations.h"

namespace tbv {

const SyntheticChange& synthetic_change(ChangeType type) {
  // Row i of the table is class index i + 1 (kChangeTypes without no_change at 0).
  const int row = class_index(type) - 1;
  if (row < 0 || row >= static_cast<int>(kSyntheticChangeTable.size()))
    fail("perturb", "{} is not a synthetic change", to_string(type));
  return kSyntheticChangeTable[static_cast<std::size_t>(row)];
}

Perturbation apply_change(ChangeType type, const LocalMap& base, const PerturbOptions& options,
                          std::uint64_t seed) {
  const SyntheticChange& change = synthetic_change(type);
  PerturbRng rng(seed);
  Perturbation p = change.apply(base, options, rng);
  p.type = type;
  p.seed = seed;
  return p;
}

}  // namespace tbv
