#pragma once
// The simulator's Embree 3 scene: the TRUE ground (a 0.3 m height grid, two triangles per
// cell, cells with a NaN corner dropped) plus the box obstacles. Geometry is stored relative to
// a local origin near the scene centre so float32 keeps sub-0.1 mm precision at city
// coordinates in the thousands.
#include <embree3/rtcore.h>

#include <Eigen/Core>

#include <vector>

#include "sim/ground_surface.h"
#include "sim/sim_types.h"

namespace tbv::sim {

struct RayHit {
  bool hit = false;
  double t = 0;                     // along the (unit) direction, metres
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // city frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // unit, facing the ray origin
  int box = -1;                     // index into boxes(), -1 = ground
};

class SimScene {
 public:
  SimScene(const HeightGrid& ground, std::vector<SimBox> boxes);
  ~SimScene();
  SimScene(const SimScene&) = delete;
  SimScene& operator=(const SimScene&) = delete;

  /// One ray from a city-frame origin along a unit direction, hits within (t_near, t_far].
  RayHit cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double t_far,
              double t_near = 0.0) const;
  /// A coherent packet of up to 16 rays sharing one origin (camera pixels of a 4x4 tile).
  /// `valid[i]` false skips ray i.
  void cast16(const Eigen::Vector3d& origin, const Eigen::Vector3d* unit_dirs, const bool* valid,
              double t_far, RayHit* hits) const;

  /// Compact results of a 16-ray packet for the camera renderer: distance, unit geometric
  /// normal facing the ray origin, box index (-1 = ground), hit flag.
  struct Hits16 {
    alignas(64) float t[16];
    alignas(64) float nx[16];
    alignas(64) float ny[16];
    alignas(64) float nz[16];
    int box[16];
    bool hit[16];
  };
  /// Same rays as cast16, unit directions given per component (64-byte aligned arrays);
  /// `valid[i]` false skips ray i. Each ray is first clipped to the slab between the lowest and
  /// the highest vertex of the scene (exact: nothing can be hit outside it), so rays into the
  /// sky cost nothing and grazing rays stop early.
  void cast16(const Eigen::Vector3d& origin, const float* dir_x, const float* dir_y, const float* dir_z,
              const bool* valid, float t_far, Hits16& hits) const;

  const std::vector<SimBox>& boxes() const { return boxes_; }
  const Eigen::Vector3d& local_origin() const { return origin_; }
  std::size_t ground_triangles() const { return ground_triangles_; }

 private:
  RayHit make_hit(bool hit, float t, float ngx, float ngy, float ngz, unsigned geom, unsigned prim,
                  const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned ground_geom_ = RTC_INVALID_GEOMETRY_ID;
  unsigned box_geom_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<SimBox> boxes_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  float z_min_ = 0, z_max_ = 0;  // vertical extent of all vertices, relative to origin_
  std::size_t ground_triangles_ = 0;
};

}  // namespace tbv::sim
