#pragma once
// The ego-view map (docs/method.md §6): a LocalMap drawn in one camera at full resolution, RGB,
// black background, layers back to front as the BEV (no stop lines):
//   1 drivable areas (100,100,100), within egoview.drivable_area_range_m (l-inf) of the ego
//   2 lane polygons (168,168,168)
//   3 lane boundaries, per lane right then left (each only if flagged): white (255,255,255),
//     yellow (250,210,1), SOLID_BLUE blue (42,130,193), NONE / UNKNOWN red (255,0,0)
//   4 crosswalks: rectangle fit and stripes, gray (169,169,169) first, white (255,255,255)
// Everything is built on the ground in metres (heights from the ground raster), triangulated,
// subdivided to egoview.max_edge_m, moved into the camera frame, clipped to the near plane,
// projected and filled pixel by pixel with the LiDAR depth test (triangle_raster.h).
#include <opencv2/core.hpp>

#include "egoview/depth_map.h"
#include "egoview/ego_geometry.h"
#include "egoview/egoview_options.h"
#include "egoview/triangle_raster.h"
#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "map/ground_raster.h"
#include "map/local_map.h"
#include "render/lane_mark_style.h"

namespace tbv {

namespace ego_colour {
inline constexpr Rgb kDrivableArea{100, 100, 100};
inline constexpr Rgb kLanePolygon{168, 168, 168};
inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kYellow{250, 210, 1};
inline constexpr Rgb kBlue{42, 130, 193};
inline constexpr Rgb kRed{255, 0, 0};
inline constexpr Rgb kCrosswalkGray{169, 169, 169};
inline constexpr Rgb kCrosswalkWhite{255, 255, 255};
}  // namespace ego_colour

/// White / yellow / blue (SOLID_BLUE) / red (NONE, UNKNOWN).
Rgb ego_mark_colour(LaneMarkType type);

/// What one ego-view image sees: the camera, the pose at the image time, the ground heights and
/// the depth map (nullptr: no occlusion test).
struct EgoViewScene {
  PinholeCamera camera;
  SE3 city_SE3_ego;
  const GroundRaster* ground = nullptr;
  const DepthMap* depth = nullptr;
};

struct EgoRenderStats {
  long drivable_area_px = 0;
  long lane_polygon_px = 0;
  long boundary_px = 0;
  long crosswalk_px = 0;
  long triangles = 0;  // camera-frame triangles submitted
};

enum class EgoLayer : std::uint8_t { drivable_area, lane_polygon, lane_boundary, crosswalk };

/// One painter call: an entity's camera-frame triangles and its colour.
struct EgoEntity {
  EgoLayer layer = EgoLayer::drivable_area;
  Rgb colour;
  std::vector<CameraTriangle> triangles;
  bool operator==(const EgoEntity& other) const {
    return layer == other.layer && colour.r == other.colour.r && colour.g == other.colour.g &&
           colour.b == other.colour.b && triangles == other.triangles;
  }
};

/// A rendered map kept for drawing variants of it (the synthetic negatives).
struct EgoRendering {
  std::vector<EgoEntity> entities;         // in painting order
  std::vector<ProjectedEntity> projected;  // one per entity
  cv::Mat image;
};

class EgoViewRenderer {
 public:
  explicit EgoViewRenderer(EgoViewOptions options = {});
  /// A fresh H x W CV_8UC3 RGB image of `local` in scene.camera.
  cv::Mat render(const LocalMap& local, const EgoViewScene& scene, EgoRenderStats* stats = nullptr) const;
  /// render(), keeping what a variant needs.
  EgoRendering render_base(const LocalMap& local, const EgoViewScene& scene,
                           EgoRenderStats* stats = nullptr) const;
  /// Exactly render(variant, scene), computed from `base` (rendered in the same scene): the
  /// painter calls of the two maps are compared, and only the pixels that the calls between their
  /// common beginning and common end can touch are repainted (a pixel outside those calls' boxes
  /// sees the same calls in the same order in both maps).
  cv::Mat render_variant(const EgoRendering& base, const LocalMap& variant, const EgoViewScene& scene) const;
  /// The painter calls of `local`, in order.
  std::vector<EgoEntity> entities(const LocalMap& local, const EgoViewScene& scene) const;
  const EgoViewOptions& options() const { return options_; }

 private:
  EgoViewOptions options_;
};

/// The scene's occlusion test with the options' slack (no depth map or occlusion off: none).
OcclusionTest occlusion_test(const EgoViewScene& scene, const EgoViewOptions& options);
/// The ground heights of a scene (fallback: the ego origin's height).
GroundHeights scene_heights(const EgoViewScene& scene);

}  // namespace tbv
