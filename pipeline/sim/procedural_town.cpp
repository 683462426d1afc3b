#include "sim/procedural_town.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "core/error.h"
#include "core/hash.h"

namespace tbv::sim {

namespace {

constexpr int kArms = 4;  // east, north, west, south: counter-clockwise
constexpr int kBikeIndex = 9;

double round_cm(double v) {
  return std::round(v * 100.0) / 100.0;
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

struct ArmLayout {
  int lanes = 1;
  double lane_width = 3.5;
  bool bike = false;
  double bike_width = 1.8;
  double half_width() const { return lanes * lane_width + (bike ? bike_width : 0.0); }
  /// Lateral offsets (left of the outward direction) of the two edges of lane `index`
  /// (kBikeIndex = the bike lane), on the inbound (positive) or outbound (negative) side,
  /// ordered inner edge first.
  std::pair<double, double> edges(int index, bool inbound) const {
    const double inner = index == kBikeIndex ? lanes * lane_width : index * lane_width;
    const double outer = index == kBikeIndex ? inner + bike_width : inner + lane_width;
    return inbound ? std::pair{inner, outer} : std::pair{-inner, -outer};
  }
};

struct LaneKey {
  int arm, inbound, index, seg;
  auto operator<=>(const LaneKey&) const = default;
};

class TownBuilder {
 public:
  TownBuilder(const TownParams& p, std::uint64_t seed) : p_(p), seed_(seed) {}

  Town build() {
    layout_arms();
    town_.ground = ground_params();
    ground_ = AnalyticGround(town_.ground);
    add_arm_lanes();
    add_intersection_lanes();
    add_crosswalks_and_stop_lines();
    add_drivable_areas();
    add_parked_cars();
    add_kerb_cars();
    finish_map();
    return std::move(town_);
  }

 private:
  // --- geometry helpers ---
  Eigen::Vector3d city3(const Eigen::Vector2d& q) const {
    const double x = round_cm(q.x()), y = round_cm(q.y());
    return {x, y, round_cm(ground_.height(x, y))};
  }
  Polyline3 offset_line(int arm, double s0, double s1, double offset) const {
    Polyline3 out;
    const double step = 3.0;
    const double dir = s1 >= s0 ? 1.0 : -1.0;
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(s1 - s0) / step)));
    for (int i = 0; i <= n; ++i) {
      const double s = s0 + dir * std::abs(s1 - s0) * i / n;
      out.push_back(city3(town_.arms[arm].point(s, offset)));
    }
    return out;
  }

  void layout_arms() {
    const ArmLayout ew{p_.lanes_ew, p_.lane_width_ew_m, false, p_.bike_width_m};
    const ArmLayout ns{p_.lanes_ns, p_.lane_width_ns_m, true, p_.bike_width_m};
    layouts_ = {ew, ns, ew, ns};
    const double hx = ns.half_width() + p_.corner_margin_m;  // box half extent along x
    const double hy = ew.half_width() + p_.corner_margin_m;
    box_half_ = {hx, hy};
    const char* names[kArms] = {"east", "north", "west", "south"};
    for (int a = 0; a < kArms; ++a) {
      TownArm arm;
      arm.name = names[a];
      arm.half_width_m = layouts_[a].half_width();
      arm.entry_s_m = p_.crosswalk_start_m + p_.crosswalk_width_m + p_.stop_gap_m;
      const double heading0 = a * M_PI / 2.0;
      const Eigen::Vector2d dir0(std::cos(heading0), std::sin(heading0));
      Eigen::Vector2d q = p_.center + dir0 * (a % 2 == 0 ? hx : hy);
      arm.centerline.push_back(q);
      const int n = static_cast<int>(p_.arm_length_m);
      for (int i = 0; i < n; ++i) {
        const double s_mid = i + 0.5;
        double h = heading0;
        if (a == 1)
          h += p_.north_curve_deg * M_PI / 180.0 *
               smoothstep((s_mid - p_.north_curve_start_m) / p_.north_curve_length_m);
        q += Eigen::Vector2d(std::cos(h), std::sin(h));
        arm.centerline.push_back(q);
      }
      town_.arms.push_back(std::move(arm));
    }
  }

  AnalyticGroundParams ground_params() const {
    AnalyticGroundParams g;
    g.reference_xy = p_.center;
    g.wave_direction_rad =
        0.6 + 0.5 * static_cast<double>(stable_hash64(fmt::format("wave{}", seed_)) % 1000) / 1000.0;
    for (const auto& arm : town_.arms) {
      Polyline2 axis{p_.center};
      axis.insert(axis.end(), arm.centerline.begin(), arm.centerline.end());
      g.road_axes.push_back(std::move(axis));
    }
    return g;
  }

  std::vector<double> breakpoints(int arm) const {
    const double s0 = town_.arms[arm].entry_s_m;
    const double end = static_cast<double>(town_.arms[arm].centerline.size() - 1);
    std::vector<double> b{s0};
    while (b.back() + p_.segment_length_m < end) b.push_back(b.back() + p_.segment_length_m);
    if (end - b.back() < p_.segment_length_m / 2 && b.size() > 1)
      b.back() = end;
    else
      b.push_back(end);
    return b;
  }

  static std::int64_t lane_id(const LaneKey& k) {
    return 40'000'000 + k.arm * 1'000'000 + k.inbound * 500'000 + k.index * 10'000 + k.seg;
  }

  std::vector<int> lane_indices(int arm) const {
    std::vector<int> idx;
    for (int k = 0; k < layouts_[arm].lanes; ++k) idx.push_back(k);
    if (layouts_[arm].bike) idx.push_back(kBikeIndex);
    return idx;
  }

  LaneMarkType inner_mark(int index) const {
    if (index == kBikeIndex) return LaneMarkType::SolidWhite;
    return index == 0 ? LaneMarkType::DoubleSolidYellow : LaneMarkType::DashedWhite;
  }
  LaneMarkType outer_mark(int arm, int index) const {
    const ArmLayout& l = layouts_[arm];
    if (index == kBikeIndex) return LaneMarkType::None;  // kerb: implicit boundary
    if (index + 1 < l.lanes) return LaneMarkType::DashedWhite;
    if (l.bike) return LaneMarkType::SolidWhite;
    return arm == 0 ? LaneMarkType::SolidWhite : LaneMarkType::None;  // west arm: no edge line
  }

  std::optional<std::int64_t> neighbour(int arm, int inbound, int index, int seg, bool left) const {
    const ArmLayout& l = layouts_[arm];
    if (left) {
      if (index == kBikeIndex) return lane_id({arm, inbound, l.lanes - 1, seg});
      if (index == 0) return lane_id({arm, 1 - inbound, 0, seg});  // opposite direction, as AV2
      return lane_id({arm, inbound, index - 1, seg});
    }
    if (index == kBikeIndex) return std::nullopt;
    if (index + 1 < l.lanes) return lane_id({arm, inbound, index + 1, seg});
    if (l.bike) return lane_id({arm, inbound, kBikeIndex, seg});
    return std::nullopt;
  }

  void add_arm_lanes() {
    for (int a = 0; a < kArms; ++a) {
      const auto b = breakpoints(a);
      segments_[a] = static_cast<int>(b.size()) - 1;
      for (int inbound = 0; inbound <= 1; ++inbound)
        for (int index : lane_indices(a))
          for (int seg = 0; seg + 1 < static_cast<int>(b.size()); ++seg) {
            LaneSegment lane;
            lane.id = lane_id({a, inbound, index, seg});
            lane.lane_type = index == kBikeIndex ? LaneType::Bike : LaneType::Vehicle;
            const auto [inner, outer] = layouts_[a].edges(index, inbound == 1);
            // Outbound lanes travel with s, inbound against it; the inner edge is on the
            // driver's left in both cases.
            const double s_from = inbound ? b[seg + 1] : b[seg];
            const double s_to = inbound ? b[seg] : b[seg + 1];
            lane.left_boundary = offset_line(a, s_from, s_to, inner);
            lane.right_boundary = offset_line(a, s_from, s_to, outer);
            lane.left_mark = inner_mark(index);
            lane.right_mark = outer_mark(a, index);
            lane.left_neighbor = neighbour(a, inbound, index, seg, true);
            lane.right_neighbor = neighbour(a, inbound, index, seg, false);
            const int last = segments_[a] - 1;
            if (!inbound) {
              if (seg < last) lane.successors.push_back(lane_id({a, 0, index, seg + 1}));
              if (seg > 0) lane.predecessors.push_back(lane_id({a, 0, index, seg - 1}));
            } else {
              if (seg > 0) lane.successors.push_back(lane_id({a, 1, index, seg - 1}));
              if (seg < last) lane.predecessors.push_back(lane_id({a, 1, index, seg + 1}));
            }
            lanes_[lane.id] = std::move(lane);
          }
    }
  }

  Polyline3 bezier(const Eigen::Vector2d& p0, const Eigen::Vector2d& d0, const Eigen::Vector2d& p3,
                   const Eigen::Vector2d& d3, bool straight) const {
    const double chord = (p3 - p0).norm();
    const double a = chord * (straight ? 1.0 / 3.0 : 0.39);
    const Eigen::Vector2d p1 = p0 + d0 * a, p2 = p3 - d3 * a;
    Polyline3 out;
    const int n = straight ? 4 : 10;
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n, u = 1 - t;
      out.push_back(city3(u * u * u * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 + t * t * t * p3));
    }
    return out;
  }

  std::int64_t add_connector(int from, int from_index, int to, int to_index, const std::string& movement) {
    const TownArm& A = town_.arms[from];
    const TownArm& B = town_.arms[to];
    const auto [ai, ao] = layouts_[from].edges(from_index, true);
    const auto [bi, bo] = layouts_[to].edges(to_index, false);
    const Eigen::Vector2d din = -A.tangent(A.entry_s_m), dout = B.tangent(B.entry_s_m);
    const bool straight = movement == "straight";
    LaneSegment lane;
    lane.id = 49'000'000 + next_connector_++;
    lane.is_intersection = true;
    lane.lane_type = from_index == kBikeIndex ? LaneType::Bike : LaneType::Vehicle;
    lane.left_boundary = bezier(A.point(A.entry_s_m, ai), din, B.point(B.entry_s_m, bi), dout, straight);
    lane.right_boundary = bezier(A.point(A.entry_s_m, ao), din, B.point(B.entry_s_m, bo), dout, straight);
    lane.left_mark = lane.right_mark = LaneMarkType::None;
    const std::int64_t pred = lane_id({from, 1, from_index, 0});
    const std::int64_t succ = lane_id({to, 0, to_index, 0});
    lane.predecessors.push_back(pred);
    lane.successors.push_back(succ);
    lanes_[pred].successors.push_back(lane.id);
    lanes_[succ].predecessors.push_back(lane.id);
    const std::int64_t id = lane.id;
    lanes_[id] = std::move(lane);
    if (from_index != kBikeIndex) {
      TownRoute r;
      r.movement = movement;
      r.from_arm = from;
      r.to_arm = to;
      for (int s = segments_[from] - 1; s >= 0; --s) r.lane_ids.push_back(lane_id({from, 1, from_index, s}));
      r.intersection_index = r.lane_ids.size();
      r.lane_ids.push_back(id);
      for (int s = 0; s < segments_[to]; ++s) r.lane_ids.push_back(lane_id({to, 0, to_index, s}));
      town_.routes.push_back(std::move(r));
    }
    return id;
  }

  void add_intersection_lanes() {
    for (int a = 0; a < kArms; ++a) {
      const ArmLayout& l = layouts_[a];
      const int opposite = (a + 2) % kArms, right = (a + 1) % kArms, left = (a + 3) % kArms;
      std::vector<std::int64_t> straight_ids;
      for (int k = 0; k < l.lanes; ++k) straight_ids.push_back(add_connector(a, k, opposite, k, "straight"));
      if (l.bike) straight_ids.push_back(add_connector(a, kBikeIndex, opposite, kBikeIndex, "straight"));
      for (std::size_t k = 0; k < straight_ids.size(); ++k) {
        if (k > 0) lanes_[straight_ids[k]].left_neighbor = straight_ids[k - 1];
        if (k + 1 < straight_ids.size()) lanes_[straight_ids[k]].right_neighbor = straight_ids[k + 1];
      }
      add_connector(a, l.lanes - 1, right, layouts_[right].lanes - 1, "right");
      add_connector(a, 0, left, 0, "left");
    }
  }

  void add_crosswalks_and_stop_lines() {
    for (int a = 0; a < kArms; ++a) {
      TownArm& arm = town_.arms[a];
      const double hw = arm.half_width_m;
      const double s0 = p_.crosswalk_start_m, s1 = s0 + p_.crosswalk_width_m;
      PedestrianCrossing pc;
      pc.id = 48'000'000 + a;
      pc.edge1 = {city3(arm.point(s0, -hw)), city3(arm.point(s0, hw))};
      pc.edge2 = {city3(arm.point(s1, -hw)), city3(arm.point(s1, hw))};
      arm.crosswalk_ids.push_back(pc.id);
      town_.map.pedestrian_crossings.push_back(pc);
      // The pipeline's stop line runs from each intersection lane's first right-boundary vertex
      // to its first left-boundary vertex: together, the entry line across the inbound side.
      town_.stop_lines.push_back(
          {city3(arm.point(arm.entry_s_m, hw)).head<2>(), city3(arm.point(arm.entry_s_m, 0.0)).head<2>()});
    }
  }

  void add_drivable_areas() {
    std::int64_t id = 47'000'000;
    for (int a = 0; a < kArms; ++a) {
      const TownArm& arm = town_.arms[a];
      const double end = static_cast<double>(arm.centerline.size() - 1);
      DrivableArea da;
      da.id = id++;
      Polyline3 left = offset_line(a, 0.0, end, arm.half_width_m);
      Polyline3 right = offset_line(a, end, 0.0, -arm.half_width_m);
      da.boundary = left;
      da.boundary.insert(da.boundary.end(), right.begin(), right.end());
      town_.map.drivable_areas.push_back(std::move(da));
    }
    DrivableArea box;
    box.id = id++;
    const double hx = box_half_[0], hy = box_half_[1];
    for (const auto& c : {Eigen::Vector2d(hx, -hy), Eigen::Vector2d(hx, hy), Eigen::Vector2d(-hx, hy),
                          Eigen::Vector2d(-hx, -hy)})
      box.boundary.push_back(city3(p_.center + c));
    town_.map.drivable_areas.push_back(std::move(box));
  }

  void add_parked_cars() {
    static const Rgb colours[] = {{38, 40, 48}, {70, 22, 24}, {28, 28, 30},
                                  {58, 60, 66}, {24, 36, 60}, {50, 46, 40}};
    for (int i = 0; i < p_.parked_cars; ++i) {
      const std::uint64_t h = stable_hash64(fmt::format("parked_car/{}/{}", seed_, i));
      const int a = i % kArms;
      const TownArm& arm = town_.arms[a];
      const double s_max = a == 1 ? p_.north_curve_start_m - 5.0 : 150.0;  // straight parts only
      const double s = 12.0 + static_cast<double>(h % 1000) / 1000.0 * (s_max - 12.0);
      const double side = ((h >> 20) & 1) ? 1.0 : -1.0;
      const Eigen::Vector2d c = arm.point(s, side * (arm.half_width_m + 1.4));
      town_.boxes.push_back(car_box(c, car_half_extent(arm, s), colours[(h >> 8) % 6]));
    }
  }

  /// Half extents (x, y) of an axis-aligned 4.5 x 1.8 m car along the arm at s.
  static Eigen::Vector2d car_half_extent(const TownArm& arm, double s) {
    const Eigen::Vector2d along = arm.tangent(s).cwiseAbs();
    const double hl = 2.25, hwid = 0.9;
    return along.x() > along.y() ? Eigen::Vector2d(hl, hwid) : Eigen::Vector2d(hwid, hl);
  }

  /// A 1.5 m tall car box over the footprint centre c +- half, standing on the ground.
  SimBox car_box(const Eigen::Vector2d& c, const Eigen::Vector2d& half, const Rgb& colour) const {
    double zmin = 1e9;
    for (int cx = -1; cx <= 1; cx += 2)
      for (int cy = -1; cy <= 1; cy += 2)
        zmin = std::min(zmin, ground_.height(c.x() + cx * half.x(), c.y() + cy * half.y()));
    SimBox box;
    box.min_corner = Eigen::Vector3d(c.x() - half.x(), c.y() - half.y(), zmin - 0.05);
    box.max_corner = Eigen::Vector3d(c.x() + half.x(), c.y() + half.y(), ground_.height(c.x(), c.y()) + 1.5);
    box.color = colour;
    return box;
  }

  void add_kerb_cars() {
    static const Rgb colours[] = {{90, 92, 98}, {20, 22, 26}, {110, 30, 28}};
    const int arms[] = {1, 3};  // the north/south road has the bike lanes
    const ArmLayout& layout = layouts_[1];
    for (int i = 0; i < p_.kerb_cars; ++i) {
      const std::uint64_t h = stable_hash64(fmt::format("kerb_car/{}/{}", seed_, i));
      const TownArm& arm = town_.arms[arms[i % 2]];
      // The car's centre 6.5-16.5 m past the intersection entry (straight on every arm).
      const double s = arm.entry_s_m + 6.5 + static_cast<double>(h % 1000) / 1000.0 * 10.0;
      const double side = ((h >> 20) & 1) ? 1.0 : -1.0;
      // The car's inner side 0.6 m over the line between the traffic lane and the bike lane (a
      // passing ego keeps 0.2 m), so the line runs under the car's body, not just its edge.
      const double inner = layout.lanes * layout.lane_width;
      const Eigen::Vector2d c = arm.point(s, side * (inner + 0.3));
      town_.boxes.push_back(car_box(c, car_half_extent(arm, s), colours[(h >> 8) % 3]));
    }
  }

  void finish_map() {
    for (auto& [id, lane] : lanes_) {
      std::sort(lane.successors.begin(), lane.successors.end());
      std::sort(lane.predecessors.begin(), lane.predecessors.end());
      town_.map.lane_segments.push_back(std::move(lane));
    }
    town_.map.reindex();
  }

  const TownParams& p_;
  std::uint64_t seed_;
  Town town_;
  AnalyticGround ground_;
  std::array<ArmLayout, kArms> layouts_;
  std::array<double, 2> box_half_{};
  std::array<int, kArms> segments_{};
  std::map<std::int64_t, LaneSegment> lanes_;
  int next_connector_ = 0;
};

}  // namespace

Eigen::Vector2d TownArm::point(double s, double offset) const {
  TBV_CHECK(centerline.size() >= 2, name, "arm has no centreline");
  const double last = static_cast<double>(centerline.size() - 1);
  const double sc = std::clamp(s, 0.0, last);
  const std::size_t i = std::min(static_cast<std::size_t>(sc), centerline.size() - 2);
  const double f = sc - static_cast<double>(i);
  Eigen::Vector2d q = centerline[i] * (1 - f) + centerline[i + 1] * f;
  if (s > last) q += (centerline.back() - centerline[centerline.size() - 2]) * (s - last);
  if (s < 0) q += (centerline[1] - centerline[0]) * s;
  const Eigen::Vector2d t = tangent(s);
  return q + Eigen::Vector2d(-t.y(), t.x()) * offset;
}

Eigen::Vector2d TownArm::tangent(double s) const {
  const double last = static_cast<double>(centerline.size() - 1);
  const double a = std::clamp(s - 0.5, 0.0, last - 1.0);
  auto at = [&](double u) {
    const std::size_t i = std::min(static_cast<std::size_t>(u), centerline.size() - 2);
    const double f = u - static_cast<double>(i);
    return Eigen::Vector2d(centerline[i] * (1 - f) + centerline[i + 1] * f);
  };
  return (at(a + 1.0) - at(a)).normalized();
}

Town build_procedural_town(const TownParams& params, std::uint64_t seed) {
  return TownBuilder(params, seed).build();
}

}  // namespace tbv::sim
