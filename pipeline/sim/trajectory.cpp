#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "formats/feather.h"

namespace tbv::sim {

namespace {

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

/// Lane centreline: both boundaries resampled to the same count by arc length and averaged.
Polyline2 lane_centerline(const LaneSegment& lane) {
  const Polyline2 l = to_xy(lane.left_boundary), r = to_xy(lane.right_boundary);
  const double len = std::max(polyline_length(l), polyline_length(r));
  const int n = std::max(2, static_cast<int>(std::ceil(len / 0.5)) + 1);
  const Polyline2 a = resample_by_arc_length(l, n), b = resample_by_arc_length(r, n);
  Polyline2 c;
  for (int i = 0; i < n; ++i)
    c.push_back((a[static_cast<std::size_t>(i)] + b[static_cast<std::size_t>(i)]) / 2);
  return c;
}

}  // namespace

RouteDrive::RouteDrive(const VectorMap& map, const TownRoute& route, const AnalyticGround& ground,
                       const DriveOptions& o, std::int64_t start_ns, double duration_s)
    : ground_(ground), o_(o), start_ns_(start_ns) {
  double s_turn0 = 0, s_turn1 = 0;
  for (std::size_t i = 0; i < route.lane_ids.size(); ++i) {
    const LaneSegment* lane = map.find_lane(route.lane_ids[i]);
    TBV_CHECK(lane != nullptr, "sim route", "lane {} is not in the map", route.lane_ids[i]);
    Polyline2 c = lane_centerline(*lane);
    if (!path_.empty() && (path_.back() - c.front()).norm() < 1e-6) c.erase(c.begin());
    if (i == route.intersection_index) s_turn0 = polyline_length(path_);
    path_.insert(path_.end(), c.begin(), c.end());
    if (i == route.intersection_index) s_turn1 = polyline_length(path_);
  }
  cum_ = cumulative_lengths(path_);
  const double total = cum_.back();
  const bool turning = route.movement != "straight";
  auto speed_limit = [&](double s) {
    // Slow for the turn over a 12 m ramp each side, brake to a stop at the route end.
    double w = 0;
    if (turning) w = smoothstep((s - (s_turn0 - 12)) / 12) * (1 - smoothstep((s - s_turn1) / 12));
    const double v = o_.cruise_speed_mps - (o_.cruise_speed_mps - o_.turn_speed_mps) * w;
    return std::min(v, std::sqrt(2 * o_.brake_mps2 * std::max(0.0, total - s - 0.5)));
  };
  const double ahead = o_.turn_at_fraction * duration_s * (0.5 * (o_.cruise_speed_mps + o_.turn_speed_mps));
  double s = std::max(0.0, s_turn0 - ahead);
  const int steps = static_cast<int>(std::ceil(duration_s * 1000.0)) + 2000;
  s_of_ms_.reserve(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    s_of_ms_.push_back(s);
    s = std::min(total, s + 0.001 * speed_limit(s));
  }
}

double RouteDrive::arc_length_at(double t) const {
  const double k = std::clamp(t * 1000.0, 0.0, static_cast<double>(s_of_ms_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(k), s_of_ms_.size() - 2);
  const double f = k - static_cast<double>(i);
  return s_of_ms_[i] * (1 - f) + s_of_ms_[i + 1] * f;
}

Eigen::Vector2d RouteDrive::point(double s) const {
  return point_at_arc_length(path_, s);
}

SE3 RouteDrive::pose_at(std::int64_t ts) const {
  const double t = static_cast<double>(ts - start_ns_) * 1e-9;
  const double s = arc_length_at(t);
  const Eigen::Vector2d p = point(s);
  // Heading from a +-1.5 m chord: smooth across the polyline's vertices.
  const double total = cum_.back();
  Eigen::Vector2d d = point(std::min(total, s + 1.5)) - point(std::max(0.0, s - 1.5));
  if (d.norm() < 1e-9) d = Eigen::Vector2d::UnitX();
  const Eigen::Vector3d n = ground_.normal(p.x(), p.y());
  Eigen::Vector3d x(d.x(), d.y(), 0.0);
  x = (x - n * n.dot(x)).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = n.cross(x);
  R.col(2) = n;
  return SE3(R, Eigen::Vector3d(p.x(), p.y(), ground_.height(p.x(), p.y()) + o_.ego_height_m));
}

LoggedPoses::LoggedPoses(const std::filesystem::path& pose_file) {
  const auto t = feather::Table::read_file(pose_file);
  const auto ts = t.values<std::int64_t>("timestamp_ns");
  const auto qw = t.doubles("qw"), qx = t.doubles("qx"), qy = t.doubles("qy"), qz = t.doubles("qz");
  const auto tx = t.doubles("tx_m"), ty = t.doubles("ty_m"), tz = t.doubles("tz_m");
  std::vector<std::size_t> order(ts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ts[a] < ts[b]; });
  for (std::size_t i : order) {
    ts_.push_back(ts[i]);
    poses_.push_back(SE3::from_quaternion(qw[i], qx[i], qy[i], qz[i], tx[i], ty[i], tz[i], t.source()));
  }
  TBV_CHECK(!ts_.empty(), pose_file.string(), "no poses");
}

SE3 LoggedPoses::pose_at(std::int64_t ts) const {
  if (ts <= ts_.front()) return poses_.front();
  if (ts >= ts_.back()) return poses_.back();
  const auto it = std::upper_bound(ts_.begin(), ts_.end(), ts);
  const std::size_t j = static_cast<std::size_t>(it - ts_.begin()), i = j - 1;
  const double f = static_cast<double>(ts - ts_[i]) / static_cast<double>(ts_[j] - ts_[i]);
  const Eigen::Quaterniond q = poses_[i].quaternion().slerp(f, poses_[j].quaternion());
  return SE3(q.normalized().toRotationMatrix(),
             poses_[i].translation() * (1 - f) + poses_[j].translation() * f);
}

}  // namespace tbv::sim
