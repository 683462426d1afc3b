// The crosswalk changes: delete a nearby crosswalk, insert a synthetic one across a lane
// (docs/method.md §7.4.5-7.4.6).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"
#include "perturb/perturb_json.h"
#include "perturb/perturbations.h"
#include "render/stroke_geometry.h"

namespace tbv {
namespace {

using nlohmann::json;

Perturbation impossible(std::string reason, int attempts = 0) {
  Perturbation p;
  p.reason = std::move(reason);
  p.attempts = attempts;
  return p;
}

Polyline2 crossing_hull(const PedestrianCrossing& c) {
  return convex_hull(
      {c.edge1[0].head<2>(), c.edge1[1].head<2>(), c.edge2[0].head<2>(), c.edge2[1].head<2>()});
}

/// Where a crosswalk's pixels can be: its 4 vertices and the rectangle the rasterizer fits.
Eigen::AlignedBox2d crossing_box(const PedestrianCrossing& c) {
  Eigen::AlignedBox2d box;
  extend_box(box, crossing_hull(c));
  if (const auto r = fit_crosswalk_rectangle({c.edge1[0].head<2>(), c.edge1[1].head<2>()},
                                             {c.edge2[0].head<2>(), c.edge2[1].head<2>()}))
    extend_box(box, Polyline2{r->v0, r->v1, r->v2, r->v3});
  return box;
}

/// One draw of the insertion: a crosswalk, or the reason this draw was rejected.
struct InsertDraw {
  std::optional<PedestrianCrossing> crossing;
  std::int64_t lane_id = 0;
  int k = 0;
  double width_m = 0.0;
  double max_iou = 0.0;
};

class CrosswalkInserter {
 public:
  CrosswalkInserter(const LocalMap& base, const PerturbOptions& options) : base_(base), options_(options) {
    for (const LocalLane& lane : base.lanes) {
      road_.push_back(lane.lane.polygon());
      weights_.push_back(lane.lane.is_intersection ? options.crosswalk_intersection_weight
                                                   : options.crosswalk_other_weight);
    }
    for (const LocalCrossing& c : base.crossings) hulls_.push_back(crossing_hull(c.crossing));
  }

  bool has_lanes() const { return !road_.empty(); }

  InsertDraw draw(PerturbRng& rng) const {
    InsertDraw d;
    const LaneSegment& lane = base_.lanes[rng.weighted_index(weights_)].lane;
    const int n = options_.crosswalk_centerline_points;
    d.lane_id = lane.id;
    d.k = rng.uniform_int(1, n - 2);
    const Polyline2 centre = lane.centerline_xy(n);
    if (static_cast<int>(centre.size()) < n) return d;
    const Eigen::Vector2d& p = centre[d.k];
    const auto near_ego = [&](const Eigen::Vector2d& q) {
      return linf_distance(q, base_.centre()) < options_.nonfringe_m;
    };
    if (!near_ego(centre[d.k - 1]) && !near_ego(p) && !near_ego(centre[d.k + 1])) return d;
    const Eigen::Vector2d chord = centre[d.k + 1] - centre[d.k - 1];
    if (!(chord.norm() > 1e-9)) return d;
    const Eigen::Vector2d tangent = chord.normalized();
    const Eigen::Vector2d normal = left_perpendicular(tangent);
    // The road-spanning segment: the piece of the normal line inside the road that holds p.
    const auto intervals = intervals_inside(road_, p, normal);
    const auto piece = std::find_if(intervals.begin(), intervals.end(),
                                    [](const LineInterval& i) { return i.t0 <= 0.0 && 0.0 <= i.t1; });
    if (piece == intervals.end() || !(piece->t1 - piece->t0 > 1e-6)) return d;
    const Eigen::Vector2d a = p + piece->t1 * normal;  // the crossing on the +normal side
    const Eigen::Vector2d b = p + piece->t0 * normal;
    d.width_m = std::clamp(rng.normal(options_.crosswalk_width_mean_m, options_.crosswalk_width_sigma_m),
                           options_.crosswalk_width_min_m, options_.crosswalk_width_max_m);
    // Edge 1 = A -> B runs along -normal, so its left is +tangent: the crosswalk extends
    // forward along the lane from the sampled waypoint.
    const Eigen::Vector2d shift = d.width_m * tangent;
    const double z = lane.centerline(n)[d.k].z();
    PedestrianCrossing c;
    c.id = kSyntheticCrosswalkId;
    c.edge1 = {Eigen::Vector3d(a.x(), a.y(), z), Eigen::Vector3d(b.x(), b.y(), z)};
    c.edge2 = {Eigen::Vector3d(a.x() + shift.x(), a.y() + shift.y(), z),
               Eigen::Vector3d(b.x() + shift.x(), b.y() + shift.y(), z)};
    const Polyline2 hull = crossing_hull(c);
    for (const Polyline2& other : hulls_) d.max_iou = std::max(d.max_iou, convex_iou(hull, other));
    if (d.max_iou < options_.crosswalk_max_iou) d.crossing = c;
    return d;
  }

 private:
  const LocalMap& base_;
  const PerturbOptions& options_;
  std::vector<Polyline2> road_;
  std::vector<double> weights_;
  std::vector<Polyline2> hulls_;
};

}  // namespace

Perturbation delete_crosswalk(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng) {
  std::vector<std::size_t> nearby;
  for (std::size_t i = 0; i < base.crossings.size(); ++i)
    if (crossing_is_near(base.crossings[i].crossing, base.centre(), options.nonfringe_m)) nearby.push_back(i);
  if (nearby.empty()) return impossible(fmt::format("no crosswalk within {} m", options.nonfringe_m));
  const std::size_t chosen = nearby[rng.index(nearby.size())];
  Perturbation p;
  p.ok = true;
  p.attempts = 1;
  p.map = base;
  const PedestrianCrossing& crossing = base.crossings[chosen].crossing;
  p.entities = {crossing.id};
  p.old_state.push_back(crosswalk_json(crossing));
  p.change_box = crossing_box(crossing);
  p.parameters = {{"crosswalk_id", crossing.id}, {"candidates", nearby.size()}};
  p.map.crossings.erase(p.map.crossings.begin() + static_cast<std::ptrdiff_t>(chosen));
  return p;
}

Perturbation insert_crosswalk(const LocalMap& base, const PerturbOptions& options, PerturbRng& rng) {
  const CrosswalkInserter inserter(base, options);
  if (!inserter.has_lanes()) return impossible("no lane in the local map");
  for (int attempt = 1; attempt <= options.max_attempts; ++attempt) {
    const InsertDraw d = inserter.draw(rng);
    if (!d.crossing) continue;
    Perturbation p;
    p.ok = true;
    p.attempts = attempt;
    p.map = base;
    p.entities = {d.crossing->id};
    p.new_state.push_back(crosswalk_json(*d.crossing));
    p.change_box = crossing_box(*d.crossing);
    p.parameters = {{"lane_id", d.lane_id}, {"k", d.k}, {"width_m", d.width_m}, {"max_iou", d.max_iou}};
    p.map.crossings.push_back(LocalCrossing{*d.crossing, true});
    return p;
  }
  return impossible(fmt::format("no valid crosswalk after {} attempts", options.max_attempts),
                    options.max_attempts);
}

nlohmann::json sidecar_json(const Perturbation& p, const std::string& log_id, std::int64_t timestamp_ns,
                            const Eigen::Vector2d& ego_xy) {
  json out = {{"format", "tbvgen.perturbation/1"},
              {"log_id", log_id},
              {"timestamp_ns", timestamp_ns},
              {"change_type", std::string(to_string(p.type))},
              {"class_index", class_index(p.type)},
              {"status", p.ok ? "ok" : "impossible"},
              {"reason", p.ok ? json(nullptr) : json(p.reason)},
              {"seed", fmt::format("{:016x}", p.seed)},
              {"attempts", p.attempts},
              {"ego_xy", {ego_xy.x(), ego_xy.y()}},
              {"entities", p.entities},
              {"parameters", p.parameters},
              {"old", p.old_state},
              {"new", p.new_state},
              {"change_box", box_json(p.change_box)}};
  return out;
}

}  // namespace tbv
