#pragma once
// The simulator's Embree 3 scene: the TRUE ground (a 0.3 m height grid, two triangles per
// cell, cells with a NaN corner dropped) plus the box obstacles. Geometry is stored relative to
// a local origin near the scene centre so float32 keeps sub-0.1 mm precision at city
// coordinates in the thousands.
//
// Embree's triangle test is not watertight: a ray through (within float rounding of) a vertex
// or an edge shared by several triangles can miss all of them and go on under the ground,
// where it meets nothing (a sky-coloured pixel on the road) or the underside of a slope ahead.
// The ground is closed wherever its cells are complete, so such a slip is recognisable: a ray
// that misses although it ends under the surface of a complete cell, or that hits the ground
// from below. Every cast re-casts such a ray along a direction turned by 2e-5 rad sideways (off
// the vertex by far more than the rounding, by well under a pixel: 0.9 mm at 45 m) and keeps
// that hit when it is a proper one.
#include <Eigen/Core>
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "sim/ground_surface.h"
#include "sim/sim_types.h"

namespace tbv::sim {

struct RayHit {
  bool hit = false;
  double t = 0;                                       // along the (unit) direction, metres
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // city frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, facing the ray origin
  int box = -1;                                       // index into boxes(), -1 = ground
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
  /// A coherent packet of up to 16 rays sharing one origin (camera pixels, e.g. 16 of one image row).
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
  /// Rays re-cast so far because they slipped through the ground (see the file comment).
  std::uint64_t slipped_rays_recast() const { return recast_.load(std::memory_order_relaxed); }

 private:
  RayHit make_hit(bool hit, float t, float ngx, float ngy, float ngz, unsigned geom, unsigned prim,
                  const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  /// True when the hit (geometry `geom`, geometric normal ng) is the ground seen from below
  /// along direction d: the ray is under the surface.
  bool ground_from_below(unsigned geom, float ngx, float ngy, float ngz, float dx, float dy, float dz) const {
    const float facing = ngx * dx + ngy * dy + ngz * dz;
    return geom == ground_geom_ && (ngz >= 0 ? facing : -facing) > 0;
  }
  /// True when a ray from local origin `o` along unit `d`, cast up to `t_end`, that found (`hit`,
  /// geometry `geom`, normal `ng`) must have slipped through the ground (see the file comment).
  bool slipped(const float* o, const float* d, bool hit, unsigned geom, const float* ng, float t_end) const;
  /// Height of the triangulated ground in cell (r, c) at fractions (fx, fy) of the cell, local.
  double ground_height(std::size_t r, std::size_t c, double fx, double fy) const;
  /// Re-casts a slipped ray along the nudged direction; true (and `rh` replaced) when that finds
  /// a proper hit.
  bool recast_nudged(RTCRayHit& rh, float t_near, float t_far) const;
  /// The packet version: re-casts the active lanes of `rh` (after rtcIntersect16) that slipped;
  /// `t_far[i]` is lane i's far limit as it was cast.
  void repair_slips(RTCRayHit16& rh, const int* mask, const float* t_far) const;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned ground_geom_ = RTC_INVALID_GEOMETRY_ID;
  unsigned box_geom_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<SimBox> boxes_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  float z_min_ = 0, z_max_ = 0;  // vertical extent of all vertices, relative to origin_
  // Which ground cells are triangulated (row-major, rows-1 x cols-1), the vertex heights and the
  // grid's first vertex relative to origin_: what tells a slipped ray from a true miss.
  std::vector<std::uint8_t> complete_cell_;
  std::vector<float> vertex_z_;  // grid vertex heights, row-major, local (0 where NaN)
  std::size_t cell_rows_ = 0, cell_cols_ = 0;
  double grid_x0_ = 0, grid_y0_ = 0, grid_res_ = 1;
  std::size_t ground_triangles_ = 0;
  mutable std::atomic<std::uint64_t> recast_{0};  // rare: one increment per slipped ray
};

}  // namespace tbv::sim
