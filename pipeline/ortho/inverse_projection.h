#pragma once
// Inverse (backward) projection of the orthoimage: for every BEV pixel, its ground point is
// projected into each buffered image and sampled bilinearly (docs/method.md §11 item 1,
// docs/performance.md §F3).
//
//  * Heights: a per-frame height table, the mesh triangles rasterised onto the canvas (pixel
//    centre inside the triangle's xy, barycentric z; on shared edges the first triangle in mesh
//    order wins). The ground filter (|z - h| <= 0.3 m or z < h of the 0.3 m raster) removes
//    pixels whose mesh height disagrees with the raster; pixels without mesh stay unobserved.
//  * Culling: 64x64-pixel tiles; a tile is skipped for an image when its 8-corner box is entirely
//    behind the camera, entirely off one side of the image, or farther than max_range_m.
//  * Per pixel and image: in front of the camera (z > min_range), within max_range_m (Euclidean,
//    camera centre to point), inside the image with a full bilinear neighbourhood, not on an
//    ego-mask pixel, the triangle's up normal facing the camera; then only if its key beats the
//    pixel's current best: an Embree occlusion ray from the camera centre, stopping
//    occlusion_epsilon_m short of the point (16-ray packets).
//  * Selection: the same ObservationKey as raycast mode; pixels of one tile are owned by one task.
#include <opencv2/core.hpp>

#include <vector>

#include "geometry/triangle_mesh.h"
#include "map/ground_raster.h"
#include "ortho/embree_scene.h"
#include "ortho/ortho_renderer.h"
#include "render/bev_canvas.h"

namespace tbv {

struct HeightTable {
  cv::Mat z;    // CV_32F, NaN = no ground
  cv::Mat tri;  // CV_32S, triangle index, -1 = none
};

class InverseProjector {
 public:
  InverseProjector(const TriangleMesh& city_mesh, const EmbreeScene& scene, const OrthoOptions& options,
                   const GroundRaster* raster);

  HeightTable height_table(const BevCanvas& canvas) const;
  /// Writes rgb (CV_8UC3) and valid (CV_8U, 255 observed, else 0) on `canvas`.
  void render(const BevCanvas& canvas, const std::vector<const CameraImage*>& images, cv::Mat& rgb,
              cv::Mat& valid) const;

 private:
  const TriangleMesh& mesh_;
  const EmbreeScene& scene_;
  OrthoOptions options_;
  const GroundRaster* raster_;
};

}  // namespace tbv
