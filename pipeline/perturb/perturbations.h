#pragma once
// The synthetic map changes of TbV (docs/method.md §7), each an edited copy of a frame's
// local vector map. Every change is drawn from its own seeded PerturbRng, is bounded
// (options.max_attempts) and is audited: the result says what was changed (entity ids, old and
// new attributes and geometry in city coordinates), or why the change is impossible for this
// frame. Deviations from the reference code: docs/stages/perturb.md.
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "map/change_type.h"
#include "map/local_map.h"
#include "perturb/perturb_options.h"
#include "perturb/rng.h"

namespace tbv {

/// Ids given to the lanes and crosswalks a change adds (the reference's -500 + i for bike lanes).
inline constexpr std::int64_t kFirstBikeLaneId = -500;
inline constexpr std::int64_t kSyntheticCrosswalkId = -600;

/// One side of one lane of the local map.
struct BoundaryRef {
  std::int64_t lane_id = 0;
  BoundarySide side = BoundarySide::Left;
  bool operator==(const BoundaryRef&) const = default;
};

struct Perturbation {
  ChangeType type = ChangeType::NoChange;
  bool ok = false;
  std::string reason;  // why it is impossible (empty when ok)
  std::uint64_t seed = 0;
  int attempts = 0;                       // candidate draws made (0 when impossible before any draw)
  LocalMap map;                           // the edited copy of the local map (only meaningful when ok)
  std::vector<std::int64_t> entities;     // affected lane / crosswalk ids (the walk order for lanes)
  std::vector<BoundaryRef> edited_sides;  // lane-marking changes: every boundary side edited
  nlohmann::json parameters = nlohmann::json::object();  // the draws (chosen seed entity, k, width...)
  nlohmann::json old_state = nlohmann::json::array();    // entity records before the change
  nlohmann::json new_state = nlohmann::json::array();    // ... and after
  Eigen::AlignedBox2d change_box;  // city xy box of every changed entity (empty when impossible)
};

// The function of each row of TBV_SYNTHETIC_CHANGES (map/change_type.h): one change applied to
// a copy of `base`, drawing from `rng` only.
#define TBV_DECLARE_CHANGE(type, index, name, apply, ...) \
  Perturbation apply(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng);
TBV_SYNTHETIC_CHANGES(TBV_DECLARE_CHANGE)
#undef TBV_DECLARE_CHANGE

/// What the ego-view gate tests of an applied change (egoview/change_gate.h).
enum class ChangedGeometry {
  EditedSides,         // the edited boundary sides, from the base map
  BikeLanes,           // the added bike lanes' new lines
  DeletedCrosswalks,   // the removed crosswalks' rings, from the base map
  InsertedCrosswalks,  // the added crosswalks' rings, from the edited map
};

/// One row of TBV_SYNTHETIC_CHANGES as the perturber uses it.
struct SyntheticChange {
  ChangeType type;
  Perturbation (*apply)(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng);
  ChangedGeometry geometry;
  std::string_view knobs;  // perturb.* keys read besides perturb.fringe_m, space-separated
};

/// The synthetic changes in class-index order (= kChangeTypes without no_change).
inline constexpr std::array kSyntheticChangeTable = {
#define TBV_SYNTHETIC_CHANGE(type, index, name, apply, geometry, knobs) \
  SyntheticChange{ChangeType::type, &(apply), ChangedGeometry::geometry, (knobs)},
    TBV_SYNTHETIC_CHANGES(TBV_SYNTHETIC_CHANGE)
#undef TBV_SYNTHETIC_CHANGE
};
static_assert(
    [] {
      if (kSyntheticChangeTable.size() != kSyntheticChangeCount) return false;
      for (std::size_t i = 0; i < kSyntheticChangeCount; ++i)
        if (kSyntheticChangeTable[i].type != kChangeTypes[i + 1].type) return false;
      return true;
    }(),
    "kSyntheticChangeTable must be kChangeTypes without no_change, in the same order");

/// The synthetic change types in class-index order, the order perturb_frame applies them in.
inline constexpr std::array<ChangeType, kSyntheticChangeCount> kSyntheticChanges = [] {
  std::array<ChangeType, kSyntheticChangeCount> out{};
  for (std::size_t i = 0; i < kSyntheticChangeCount; ++i) out[i] = kSyntheticChangeTable[i].type;
  return out;
}();

/// The row of a synthetic change; tbv::Error for no_change (or a value outside the enum).
const SyntheticChange& synthetic_change(ChangeType type);

/// Applies one change to a copy of `base` with PerturbRng(seed): the row's function, then the
/// result's type and seed.
Perturbation apply_change(ChangeType type, const LocalMap& base, const PerturbOptions& options,
                          std::uint64_t seed);

// Shared helpers (docs/method.md §7.2), public for tests.

/// Successor walk from `start`: while shorter than `length`, the last lane has successors and
/// EVERY successor is in the local map, append one chosen uniformly. Stops early (instead of
/// looping) when the chosen successor is already on the path or `accept` rejects it.
std::vector<std::int64_t> successor_walk(const LocalMap& local, std::int64_t start, int length,
                                         PerturbRng& rng,
                                         bool (*accept)(const LocalMap&, std::int64_t) = nullptr);
/// The sides a marking change edits for a path and a side S: each path lane's S side, and the
/// shared side of its S neighbour when that neighbour is in the local map (its opposite side if
/// it points back at the lane — same direction —, its S side otherwise). Unique, in order.
std::vector<BoundaryRef> propagated_sides(const LocalMap& local, const std::vector<std::int64_t>& path,
                                          BoundarySide side);
/// Follows right-neighbour ids to the end; nullopt when an id is not in the local map (or loops).
std::optional<std::int64_t> rightmost_lane(const LocalMap& local, std::int64_t start);

/// Sidecar JSON of one perturbation (docs/stages/perturb.md, "Sidecars").
nlohmann::json sidecar_json(const Perturbation& p, const std::string& log_id, std::int64_t timestamp_ns,
                            const Eigen::Vector2d& ego_xy);

std::string_view side_name(BoundarySide side);

}  // namespace tbv
