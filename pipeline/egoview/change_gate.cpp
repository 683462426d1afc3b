#include "egoview/change_gate.h"

#include <algorithm>

namespace tbv {
namespace {

Polyline3 closed_ring(const PedestrianCrossing& c) {
  return {c.edge1[0], c.edge1[1], c.edge2[1], c.edge2[0], c.edge1[0]};
}

const PedestrianCrossing* find_crossing(const LocalMap& map, std::int64_t id) {
  for (const LocalCrossing& c : map.crossings)
    if (c.crossing.id == id) return &c.crossing;
  return nullptr;
}

}  // namespace

nlohmann::json GateResult::to_json() const {
  return {{"samples", samples}, {"in_image", in_image}, {"unoccluded", unoccluded}, {"visible", visible}};
}

std::vector<Polyline3> changed_geometry(const Perturbation& p, const LocalMap& base) {
  std::vector<Polyline3> out;
  if (!p.ok || p.type == ChangeType::NoChange) return out;
  const ChangedGeometry geometry = synthetic_change(p.type).geometry;
  switch (geometry) {
    case ChangedGeometry::EditedSides:
      for (const BoundaryRef& side : p.edited_sides) {
        const LocalLane* lane = base.find_lane(side.lane_id);
        if (lane == nullptr) continue;
        out.push_back(side.side == BoundarySide::Left ? lane->lane.left_boundary : lane->lane.right_boundary);
      }
      break;
    case ChangedGeometry::BikeLanes: {
      const bool overlay = p.parameters.value("style", std::string()) == "reference_overlay";
      for (const LocalLane& lane : p.map.lanes) {
        if (lane.lane.lane_type != LaneType::Bike) continue;
        if (std::find(p.entities.begin(), p.entities.end(), lane.lane.id) == p.entities.end()) continue;
        out.push_back(lane.lane.left_boundary);
        if (overlay) out.push_back(lane.lane.right_boundary);
      }
      break;
    }
    case ChangedGeometry::DeletedCrosswalks:
    case ChangedGeometry::InsertedCrosswalks: {
      const LocalMap& source = geometry == ChangedGeometry::DeletedCrosswalks ? base : p.map;
      for (std::int64_t id : p.entities)
        if (const PedestrianCrossing* c = find_crossing(source, id)) out.push_back(closed_ring(*c));
      break;
    }
  }
  return out;
}

GateResult sample_visibility(const std::vector<Polyline3>& city_polylines, const EgoViewScene& scene,
                             const EgoViewOptions& options) {
  GateResult r;
  const GroundHeights heights = scene_heights(scene);
  const SE3 camera_SE3_city = scene.camera.camera_SE3_ego() * scene.city_SE3_ego.inverse();
  struct Sample {
    Eigen::Vector3d cam;
    ImagePoint ip;
  };
  std::vector<Sample> valid;
  for (const Polyline3& line : city_polylines) {
    // Changed entities are tens of metres; a longer one is corrupt input, not densified.
    if (!(polyline_length(to_xy(line)) <= 1000.0)) continue;
    const Polyline2 xy = densify(to_xy(line), options.gate_spacing_m);
    for (const Eigen::Vector2d& p : xy) {
      ++r.samples;
      const Eigen::Vector3d cam = camera_SE3_city * Eigen::Vector3d(p.x(), p.y(), heights.at(p.x(), p.y()));
      const ImagePoint ip = scene.camera.project_camera(cam);
      if (scene.camera.is_valid(ip)) valid.push_back({cam, ip});
    }
  }
  r.in_image = static_cast<int>(valid.size());
  double d_max = 0.0;
  for (const Sample& s : valid) d_max = std::max(d_max, s.cam.norm());
  OcclusionTest test = occlusion_test(scene, options);
  if (!options.gate_occlusion) test.depth = nullptr;
  for (const Sample& s : valid) {
    const auto pixel = scene.camera.pixel_containing(s.ip);
    if (pixel && test.visible(s.cam.z(), s.cam.norm(), d_max, pixel->col, pixel->row)) ++r.unoccluded;
  }
  r.visible = r.unoccluded > 0;
  return r;
}

}  // namespace tbv
