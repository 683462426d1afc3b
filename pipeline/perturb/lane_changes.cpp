// The lane changes: delete a marking, change its colour or its dash/solid structure, add a
// bike lane (docs/method.md §7.4.1-7.4.4).
#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <span>
#include <string>

#include "perturb/mark_substitution.h"
#include "perturb/perturb_json.h"
#include "perturb/perturbations.h"

namespace tbv {
namespace {

using nlohmann::json;

BoundarySide opposite(BoundarySide side) {
  return side == BoundarySide::Left ? BoundarySide::Right : BoundarySide::Left;
}

const std::optional<std::int64_t>& neighbour(const LaneSegment& lane, BoundarySide side) {
  return side == BoundarySide::Left ? lane.left_neighbor : lane.right_neighbor;
}

LaneMarkType& mark_of(LaneSegment& lane, BoundarySide side) {
  return side == BoundarySide::Left ? lane.left_mark : lane.right_mark;
}

const Polyline3& boundary_of(const LaneSegment& lane, BoundarySide side) {
  return side == BoundarySide::Left ? lane.left_boundary : lane.right_boundary;
}

bool& render_flag(LocalLane& lane, BoundarySide side) {
  return side == BoundarySide::Left ? lane.render_left : lane.render_right;
}

json boundary_json(LocalLane& lane, BoundarySide side) {
  return {{"kind", "lane_boundary"},
          {"lane_id", lane.lane.id},
          {"side", std::string(side_name(side))},
          {"mark_type", std::string(to_string(mark_of(lane.lane, side)))},
          {"rendered", render_flag(lane, side)},
          {"polyline", polyline_json(boundary_of(lane.lane, side))}};
}

Perturbation impossible(std::string reason) {
  Perturbation p;
  p.reason = std::move(reason);
  return p;
}

/// The markings of the local map with a sample within the non-fringe radius that `keep` accepts.
template <typename Keep>
std::vector<LocalLaneMarking> nonfringe_markings(const LocalMap& local, const PerturbOptions& options,
                                                 Keep keep) {
  std::vector<LocalLaneMarking> out;
  for (LocalLaneMarking& m : local.lane_markings())
    if (keep(m.mark_type) && any_sample_within_linf(m.polyline, local.centre(), options.nonfringe_m))
      out.push_back(std::move(m));
  return out;
}

/// Edits every propagated side of a walk from the chosen marking with `edit` and records it.
template <typename Edit>
Perturbation edit_walk(const LocalMap& base, const LocalLaneMarking& seed_marking, int walk_length,
                       PerturbRng& rng, Edit edit) {
  Perturbation p;
  p.ok = true;
  p.attempts = 1;
  p.map = base;
  const std::vector<std::int64_t> path = successor_walk(base, seed_marking.lane_id, walk_length, rng);
  p.entities = path;
  p.edited_sides = propagated_sides(base, path, seed_marking.side);
  for (const BoundaryRef& ref : p.edited_sides) {
    LocalLane& lane = *p.map.find_lane(ref.lane_id);
    p.old_state.push_back(boundary_json(lane, ref.side));
    edit(lane, ref.side);
    p.new_state.push_back(boundary_json(lane, ref.side));
    extend_box(p.change_box, boundary_of(lane.lane, ref.side));
  }
  p.parameters = {{"seed_lane_id", seed_marking.lane_id},
                  {"side", std::string(side_name(seed_marking.side))},
                  {"seed_mark_type", std::string(to_string(seed_marking.mark_type))},
                  {"path", path}};
  return p;
}

/// Colour and structure changes: one marking among those with a substitute, one new type drawn
/// from its table entry, applied to the whole walk and the shared neighbour sides.
template <typename Table>
Perturbation retype_marking(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng, Table table,
                            const std::string& no_candidate_reason) {
  const auto candidates =
      nonfringe_markings(base, options, [&](LaneMarkType t) { return !table(t).empty(); });
  if (candidates.empty()) return impossible(no_candidate_reason);
  const LocalLaneMarking& chosen = candidates[rng.index(candidates.size())];
  const std::span<const LaneMarkType> substitutes = table(chosen.mark_type);
  const LaneMarkType new_type = substitutes[rng.index(substitutes.size())];
  Perturbation p = edit_walk(base, chosen, options.walk_length, rng, [&](LocalLane& lane, BoundarySide side) {
    mark_of(lane.lane, side) = new_type;
  });
  p.parameters["new_mark_type"] = std::string(to_string(new_type));
  p.parameters["candidates"] = candidates.size();
  return p;
}

bool is_road_edge_lane(const LocalMap& local, std::int64_t id) {
  const LocalLane* lane = local.find_lane(id);
  return lane != nullptr && !lane->lane.right_neighbor.has_value();
}

/// The lane split at its centreline: the original id keeps the left (VEHICLE) half, the new
/// BIKE lane takes the right half; the new boundary between them is SOLID_WHITE.
void split_lane(LocalMap& map, std::int64_t id, std::int64_t bike_id,
                std::optional<std::int64_t> previous_bike, std::optional<std::int64_t> next_bike,
                Perturbation& p) {
  LocalLane& local_lane = *map.find_lane(id);
  LaneSegment& lane = local_lane.lane;
  p.old_state.push_back(lane_json(lane));
  const Polyline3 centre = lane.centerline(10);
  LaneSegment bike;
  bike.id = bike_id;
  bike.lane_type = LaneType::Bike;
  bike.is_intersection = lane.is_intersection;
  bike.left_boundary = centre;
  bike.right_boundary = lane.right_boundary;
  bike.left_mark = LaneMarkType::SolidWhite;
  bike.right_mark = lane.right_mark;
  bike.left_neighbor = lane.id;
  bike.right_neighbor = lane.right_neighbor;
  if (next_bike) bike.successors = {*next_bike};
  if (previous_bike) bike.predecessors = {*previous_bike};
  LocalLane bike_local{bike, true, local_lane.render_right};
  lane.right_boundary = centre;
  lane.right_mark = LaneMarkType::SolidWhite;
  lane.right_neighbor = bike_id;
  p.new_state.push_back(lane_json(lane));
  p.new_state.push_back(lane_json(bike));
  map.lanes.push_back(std::move(bike_local));
}

/// The reference's bike lane: a right-half BIKE lane over the untouched lane, both of its
/// boundaries SOLID_WHITE, the lane's neighbours, no successors.
void overlay_bike_lane(LocalMap& map, std::int64_t id, std::int64_t bike_id, Perturbation& p) {
  const LaneSegment& lane = map.find_lane(id)->lane;
  LaneSegment bike;
  bike.id = bike_id;
  bike.lane_type = LaneType::Bike;
  bike.is_intersection = lane.is_intersection;
  bike.left_boundary = lane.centerline(10);
  bike.right_boundary = lane.right_boundary;
  bike.left_mark = LaneMarkType::SolidWhite;
  bike.right_mark = LaneMarkType::SolidWhite;
  bike.left_neighbor = lane.left_neighbor;
  bike.right_neighbor = lane.right_neighbor;
  p.new_state.push_back(lane_json(bike));
  map.lanes.push_back(LocalLane{std::move(bike), true, true});
}

}  // namespace

std::string_view side_name(BoundarySide side) {
  return side == BoundarySide::Left ? "left" : "right";
}

std::vector<std::int64_t> successor_walk(const LocalMap& local, std::int64_t start, int length,
                                         PerturbRng& rng, bool (*accept)(const LocalMap&, std::int64_t)) {
  std::vector<std::int64_t> path = {start};
  while (static_cast<int>(path.size()) < length) {
    const LocalLane* last = local.find_lane(path.back());
    if (last == nullptr || last->lane.successors.empty()) break;
    const auto& successors = last->lane.successors;
    if (!std::all_of(successors.begin(), successors.end(),
                     [&](std::int64_t s) { return local.contains_lane(s); }))
      break;
    const std::int64_t next = successors[rng.index(successors.size())];
    if (std::find(path.begin(), path.end(), next) != path.end()) break;
    if (accept != nullptr && !accept(local, next)) break;
    path.push_back(next);
  }
  return path;
}

std::vector<BoundaryRef> propagated_sides(const LocalMap& local, const std::vector<std::int64_t>& path,
                                          BoundarySide side) {
  std::vector<BoundaryRef> out;
  const auto add = [&](BoundaryRef ref) {
    if (std::find(out.begin(), out.end(), ref) == out.end()) out.push_back(ref);
  };
  for (const std::int64_t id : path) {
    const LocalLane* lane = local.find_lane(id);
    if (lane == nullptr) continue;
    add({id, side});
    const auto& n = neighbour(lane->lane, side);
    if (!n || !local.contains_lane(*n)) continue;
    const LaneSegment& other = local.find_lane(*n)->lane;
    const auto& back = neighbour(other, opposite(side));
    // Same direction: the neighbour's opposite side is the shared boundary; opposite direction
    // (AV2 left neighbours of two-way roads): the neighbour's same-named side is.
    add({*n, back && *back == id ? opposite(side) : side});
  }
  return out;
}

std::optional<std::int64_t> rightmost_lane(const LocalMap& local, std::int64_t start) {
  std::set<std::int64_t> seen;
  std::int64_t current = start;
  for (;;) {
    const LocalLane* lane = local.find_lane(current);
    if (lane == nullptr || !seen.insert(current).second) return std::nullopt;
    if (!lane->lane.right_neighbor) return current;
    current = *lane->lane.right_neighbor;
  }
}

Perturbation delete_lane_marking(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng) {
  const auto candidates = nonfringe_markings(base, options, [](LaneMarkType t) { return is_painted(t); });
  if (candidates.empty()) return impossible("no painted non-fringe marking");
  const LocalLaneMarking& chosen = candidates[rng.index(candidates.size())];
  Perturbation p = edit_walk(base, chosen, options.walk_length, rng,
                             [](LocalLane& lane, BoundarySide side) { render_flag(lane, side) = false; });
  p.parameters["candidates"] = candidates.size();
  return p;
}

Perturbation change_lane_marking_color(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng) {
  const bool structure_implicit = options.structure_change_allows_implicit;
  Perturbation p = retype_marking(
      base, options, rng, [&](LaneMarkType t) { return colour_substitutes(t, structure_implicit); },
      "no non-fringe marking with a colour substitute");
  // The rule that decided the tables (one class per edit, mark_substitution.h).
  if (p.ok) p.parameters["structure_change_allows_implicit"] = structure_implicit;
  return p;
}

Perturbation change_lane_boundary_dash_solid(const LocalMap& base, const PerturbOptions& options,
                                             PerturbRng& rng) {
  const bool implicit = options.structure_change_allows_implicit;
  Perturbation p = retype_marking(
      base, options, rng, [&](LaneMarkType t) { return structure_substitutes(t, implicit); },
      implicit ? "no non-fringe marking with a dash/solid substitute"
               : "no painted non-fringe marking with a dash/solid substitute");
  if (p.ok) p.parameters["structure_change_allows_implicit"] = implicit;
  return p;
}

Perturbation add_bike_lane(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng) {
  for (const LocalLane& lane : base.lanes)
    if (lane.lane.lane_type == LaneType::Bike) return impossible("a BIKE lane already exists");
  std::vector<std::int64_t> candidates;
  for (const LocalLane& lane : base.lanes)
    if (lane_is_near(lane.lane, base.centre(), options.nonfringe_m)) candidates.push_back(lane.lane.id);
  if (candidates.empty()) return impossible("no non-fringe lane");
  std::optional<std::int64_t> rightmost;
  std::int64_t seed_lane = 0;
  int attempts = 0;
  while (!rightmost && attempts < options.max_attempts) {
    ++attempts;
    seed_lane = candidates[rng.index(candidates.size())];
    rightmost = rightmost_lane(base, seed_lane);
  }
  if (!rightmost) {
    Perturbation p =
        impossible(fmt::format("no rightmost lane in the local map after {} attempts", attempts));
    p.attempts = attempts;
    return p;
  }
  // Only lanes at the road's right edge: the walk stops at a successor that has a right neighbour.
  const auto path = successor_walk(base, *rightmost, options.bike_lane_walk_length, rng, &is_road_edge_lane);
  Perturbation p;
  p.ok = true;
  p.attempts = attempts;
  p.map = base;
  p.entities = path;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const std::int64_t bike_id = kFirstBikeLaneId + static_cast<std::int64_t>(i);
    extend_box(p.change_box, base.find_lane(path[i])->lane.polygon());
    if (options.bike_lane_style == BikeLaneStyle::SplitLane) {
      // Assigned, not built with ?:, which makes g++ 12 warn (falsely) of an uninitialised optional.
      std::optional<std::int64_t> previous, next;
      if (i > 0) previous = bike_id - 1;
      if (i + 1 < path.size()) next = bike_id + 1;
      split_lane(p.map, path[i], bike_id, previous, next, p);
    } else {
      overlay_bike_lane(p.map, path[i], bike_id, p);
    }
    p.entities.push_back(bike_id);
  }
  p.map.reindex();
  p.parameters = {{"style", std::string(to_string(options.bike_lane_style))},
                  {"seed_lane_id", seed_lane},
                  {"rightmost_lane_id", *rightmost},
                  {"path", path},
                  {"candidates", candidates.size()}};
  return p;
}

}  // namespace tbv
