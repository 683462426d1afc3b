#include "ortho/embree_scene.h"

#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace tbv {
namespace {

constexpr const char* kWhere = "embree scene";

void check_device(RTCDevice device, const char* step) {
  const RTCError error = rtcGetDeviceError(device);
  TBV_CHECK(error == RTC_ERROR_NONE, kWhere, "{} failed (Embree error {})", step, static_cast<int>(error));
}

Eigen::Vector3d rounded_centre(const TriangleMesh& mesh) {
  const Eigen::Vector3d centre = bounding_box(mesh).center();
  return {std::round(centre.x()), std::round(centre.y()), std::round(centre.z())};
}

}  // namespace

EmbreeScene::EmbreeScene(const TriangleMesh& city_mesh) {
  TBV_CHECK(!city_mesh.empty(), kWhere, "the mesh has no triangles");
  TBV_CHECK(has_valid_indices(city_mesh), kWhere, "a triangle names a vertex that does not exist");
  origin_ = rounded_centre(city_mesh);

  device_ = rtcNewDevice(nullptr);
  TBV_CHECK(device_ != nullptr, kWhere, "rtcNewDevice failed (Embree error {})",
            static_cast<int>(rtcGetDeviceError(nullptr)));
  scene_ = rtcNewScene(device_);
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), city_mesh.vertices.size()));
  auto* indices =
      static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                     3 * sizeof(unsigned), city_mesh.triangles.size()));
  check_device(device_, "allocating the mesh buffers");
  for (std::size_t i = 0; i < city_mesh.vertices.size(); ++i) {
    const Eigen::Vector3f v = to_local(city_mesh.vertices[i]);
    TBV_CHECK(v.allFinite(), kWhere, "vertex {} is not finite", i);
    vertices[3 * i] = v.x();
    vertices[3 * i + 1] = v.y();
    vertices[3 * i + 2] = v.z();
  }
  normals_.reserve(city_mesh.triangles.size());
  for (std::size_t i = 0; i < city_mesh.triangles.size(); ++i) {
    const auto& tri = city_mesh.triangles[i];
    for (int k = 0; k < 3; ++k) indices[3 * i + k] = tri[k];
    const Eigen::Vector3d n = (city_mesh.vertices[tri[1]] - city_mesh.vertices[tri[0]])
                                  .cross(city_mesh.vertices[tri[2]] - city_mesh.vertices[tri[0]]);
    const double norm = n.norm();
    // A degenerate triangle gets a zero normal, so it is never front-facing.
    normals_.push_back(norm > 0.0 ? Eigen::Vector3f((n / norm).cast<float>()) : Eigen::Vector3f::Zero());
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  // One thread: the BVH layout must not depend on --threads (see the header).
  oneapi::tbb::task_arena single(1);
  single.execute([&] { rtcCommitScene(scene_); });
  check_device(device_, "building the BVH");
}

EmbreeScene::~EmbreeScene() {
  if (scene_ != nullptr) rtcReleaseScene(scene_);
  if (device_ != nullptr) rtcReleaseDevice(device_);
}

SceneHit EmbreeScene::intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                                float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = org.x();
  rh.ray.org_y = org.y();
  rh.ray.org_z = org.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &rh);
  SceneHit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.hit = true;
  hit.t = rh.ray.tfar;
  hit.prim = rh.hit.primID;
  return hit;
}

bool EmbreeScene::occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                           float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray{};
  ray.org_x = org.x();
  ray.org_y = org.y();
  ray.org_z = org.z();
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.mask = 0xFFFFFFFFu;
  rtcOccluded1(scene_, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

}  // namespace tbv
