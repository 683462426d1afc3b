#pragma once
// Ego-view visibility of a change event (docs/method.md §9.3): the event's geometry (crosswalk
// ring closed by repeating its first vertex, lane polyline as it is) is resampled to
// floor(length / spacing) + 1 points spread evenly by arc length (spacing 0.10 m), lifted to 3-D,
// moved into the ego frame of the image time and projected into the front-centre camera. The
// event is visible when at least one sample is valid (PinholeCamera::is_valid: z > 0 and inside
// the image). The reference checks no occlusion; an optional depth test (e.g. against a LiDAR
// depth map) can veto samples.
//
// Heights: z = the ground raster's height at (x, y) (nearest-lower cell, as the AV2 API) when a
// raster is given and the cell is known; otherwise z = the ego origin's city height, i.e. the
// sample lies at height 0 relative to the ego frame's origin (the AV2 ego origin sits on the
// ground below the rear axle, so this is "flat ground under the car").
#include <Eigen/Core>

#include <functional>

#include "geometry/pinhole_camera.h"
#include "geometry/polyline.h"
#include "geometry/se3.h"
#include "labels/annotations.h"
#include "map/ground_raster.h"

namespace tbv {

/// Returns true when the sample at camera-frame point `cam_point`, projecting to K coordinates
/// (u, v), is NOT occluded. Called only for samples that are already valid projections.
using DepthTest = std::function<bool(const Eigen::Vector3d& cam_point, double u, double v)>;

struct VisibilityOptions {
  double spacing_m = 0.10;
  const GroundRaster* ground = nullptr;  // optional heights; not owned
  DepthTest depth_test;                  // empty = no occlusion test (the reference)
};

/// The 2-D samples of §9.3 steps 1-2 (empty for an event without geometry).
Polyline2 visibility_samples_xy(const ChangeEvent& event, double spacing_m);

/// The samples as city-frame 3-D points, heights per the rule above.
Polyline3 visibility_samples_city(const ChangeEvent& event, const SE3& city_SE3_ego,
                                  const VisibilityOptions& options);

/// True when at least one sample projects validly (and passes the depth test, if any).
bool event_visible(const ChangeEvent& event, const SE3& city_SE3_ego, const PinholeCamera& camera,
                   const VisibilityOptions& options = {});

}  // namespace tbv
