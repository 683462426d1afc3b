#pragma once
// An Embree 3 scene of a triangle mesh given in CITY coordinates: the inverse mode's occlusion
// rays, and the ray-at-a-time reference of tests (the raycast mode rasterises, mesh_view.h).
//
// Precision: city coordinates reach ~10^4 m, where float32 has a 1 mm ulp, so the scene stores
// vertices relative to a local origin (the mesh's bounding-box centre rounded to whole metres)
// and every ray is expressed in that local frame. Callers convert with to_local / to_city.
//
// Hit rules (documented in docs/stages/ortho.md, "Ray casting"):
//  * NEAREST hit along the ray in (tnear, tfar] (Embree's closest-hit query), never the
//    reference's first triangle in list order;
//  * tnear > 0: nothing at or behind the ray origin can be hit;
//  * faces: Embree reports both faces; the caller keeps a hit only when the triangle's up-facing
//    normal (from the mesh winding, not Embree's Ng) faces the ray (front_facing()). A nearest
//    hit on a back face means the ray starts below the surface; it is dropped, not passed on to
//    a farther front face, because the nearest surface is what blocks the view.
//
// Determinism: the BVH is built inside a one-thread TBB arena, so its layout (and hence which of
// two triangles sharing an edge reports an exact edge hit) does not depend on the thread count.
#include <Eigen/Core>
#include <embree3/rtcore.h>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/triangle_mesh.h"

namespace tbv {

struct SceneHit {
  bool hit = false;
  float t = 0.0f;          // distance along the (unit) direction
  std::uint32_t prim = 0;  // triangle index in the mesh
};

class EmbreeScene {
 public:
  /// tbv::Error("embree scene", ...) for an empty mesh, bad indices or an Embree failure.
  explicit EmbreeScene(const TriangleMesh& city_mesh);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene handle() const { return scene_; }
  /// The local origin in city coordinates.
  const Eigen::Vector3d& origin() const { return origin_; }
  Eigen::Vector3f to_local(const Eigen::Vector3d& city) const { return (city - origin_).cast<float>(); }
  Eigen::Vector3d to_city(const Eigen::Vector3f& local) const { return origin_ + local.cast<double>(); }

  /// Unit normal of triangle `prim` by the right-hand rule of its winding (up for the ground mesh).
  const Eigen::Vector3f& normal(std::uint32_t prim) const { return normals_[prim]; }
  /// True when the triangle's normal faces a ray travelling along `dir`.
  bool front_facing(std::uint32_t prim, const Eigen::Vector3f& dir) const {
    return normals_[prim].dot(dir) < 0.0f;
  }
  std::size_t triangles() const { return normals_.size(); }

  /// Nearest hit of one ray (local frame, unit direction) in (tnear, tfar]; slow path for tests and
  /// tools; the inverse renderer casts 16-ray occlusion packets.
  SceneHit intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;
  /// True when some triangle (either face) lies on the ray in (tnear, tfar).
  bool occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3f> normals_;
};

}  // namespace tbv
