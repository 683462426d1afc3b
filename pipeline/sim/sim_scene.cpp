#include "sim/sim_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"

namespace tbv::sim {

namespace {

void check_device(RTCDevice device, const char* what) {
  const RTCError err = rtcGetDeviceError(device);
  TBV_CHECK(err == RTC_ERROR_NONE, "embree", "{} failed (error {})", what, static_cast<int>(err));
}

Eigen::Vector3d grid_centre(const HeightGrid& g) {
  double zsum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < g.z.size(); i += 97)
    if (std::isfinite(g.z[i])) {
      zsum += g.z[i];
      ++n;
    }
  return {std::round(g.x0 + g.cols * g.res / 2), std::round(g.y0 + g.rows * g.res / 2),
          n ? std::round(zsum / static_cast<double>(n)) : 0.0};
}

/// Lowest and highest z of `n` packed xyz float vertices, folded into [lo, hi].
void extend_z(const float* xyz, std::size_t n, float& lo, float& hi) {
  for (std::size_t i = 0; i < n; ++i) {
    lo = std::min(lo, xyz[3 * i + 2]);
    hi = std::max(hi, xyz[3 * i + 2]);
  }
}

}  // namespace

SimScene::SimScene(const HeightGrid& ground, std::vector<SimBox> boxes) : boxes_(std::move(boxes)) {
  TBV_CHECK(ground.rows >= 2 && ground.cols >= 2, "sim scene", "ground grid is empty");
  origin_ = grid_centre(ground);
  device_ = rtcNewDevice(nullptr);
  TBV_CHECK(device_ != nullptr, "embree", "rtcNewDevice failed");
  scene_ = rtcNewScene(device_);

  // Ground: vertices at grid nodes, two triangles per cell whose four corners are known.
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  const std::size_t nv = ground.rows * ground.cols;
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  for (std::size_t r = 0; r < ground.rows; ++r)
    for (std::size_t c = 0; c < ground.cols; ++c) {
      const Eigen::Vector2d q = ground.vertex_xy(r, c);
      const float z = ground.at(r, c);
      float* p = v + 3 * (r * ground.cols + c);
      p[0] = static_cast<float>(q.x() - origin_.x());
      p[1] = static_cast<float>(q.y() - origin_.y());
      p[2] = std::isfinite(z) ? static_cast<float>(z - origin_.z()) : 0.0f;
    }
  vertex_z_.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) vertex_z_[i] = v[3 * i + 2];
  z_min_ = std::numeric_limits<float>::max();
  z_max_ = std::numeric_limits<float>::lowest();
  extend_z(v, nv, z_min_, z_max_);
  std::vector<unsigned> idx;
  idx.reserve((ground.rows - 1) * (ground.cols - 1) * 6);
  cell_rows_ = ground.rows - 1;
  cell_cols_ = ground.cols - 1;
  complete_cell_.assign(cell_rows_ * cell_cols_, 0);
  const Eigen::Vector2d first_vertex = ground.vertex_xy(0, 0);
  grid_x0_ = first_vertex.x() - origin_.x();
  grid_y0_ = first_vertex.y() - origin_.y();
  grid_res_ = ground.res;
  for (std::size_t r = 0; r + 1 < ground.rows; ++r)
    for (std::size_t c = 0; c + 1 < ground.cols; ++c) {
      if (!std::isfinite(ground.at(r, c)) || !std::isfinite(ground.at(r, c + 1)) ||
          !std::isfinite(ground.at(r + 1, c)) || !std::isfinite(ground.at(r + 1, c + 1)))
        continue;
      complete_cell_[r * cell_cols_ + c] = 1;
      const auto a = static_cast<unsigned>(r * ground.cols + c), b = a + 1;
      const auto d = static_cast<unsigned>((r + 1) * ground.cols + c), e = d + 1;
      idx.insert(idx.end(), {a, b, e, a, e, d});
    }
  ground_triangles_ = idx.size() / 3;
  TBV_CHECK(ground_triangles_ > 0, "sim scene", "ground grid has no complete cell");
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), ground_triangles_));
  std::memcpy(ib, idx.data(), idx.size() * sizeof(unsigned));
  rtcCommitGeometry(geom);
  ground_geom_ = rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);

  if (!boxes_.empty()) {
    RTCGeometry bg = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* bv = static_cast<float*>(rtcSetNewGeometryBuffer(bg, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), 8 * boxes_.size()));
    auto* bi = static_cast<unsigned*>(rtcSetNewGeometryBuffer(bg, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), 12 * boxes_.size()));
    // Corner k: bit 0 -> x max, bit 1 -> y max, bit 2 -> z max. 12 triangles, 2 per face.
    static const unsigned faces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                          {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    for (std::size_t b = 0; b < boxes_.size(); ++b) {
      for (unsigned k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1) ? boxes_[b].max_corner.x() : boxes_[b].min_corner.x(),
                                     (k & 2) ? boxes_[b].max_corner.y() : boxes_[b].min_corner.y(),
                                     (k & 4) ? boxes_[b].max_corner.z() : boxes_[b].min_corner.z());
        for (int a = 0; a < 3; ++a) bv[3 * (8 * b + k) + a] = static_cast<float>(corner[a] - origin_[a]);
      }
      for (int f = 0; f < 12; ++f)
        for (int a = 0; a < 3; ++a) bi[3 * (12 * b + f) + a] = static_cast<unsigned>(8 * b) + faces[f][a];
    }
    extend_z(bv, 8 * boxes_.size(), z_min_, z_max_);
    rtcCommitGeometry(bg);
    box_geom_ = rtcAttachGeometry(scene_, bg);
    rtcReleaseGeometry(bg);
  }
  rtcCommitScene(scene_);
  check_device(device_, "scene build");
}

SimScene::~SimScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

RayHit SimScene::make_hit(bool hit, float t, float ngx, float ngy, float ngz, unsigned geom, unsigned prim,
                          const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  RayHit h;
  if (!hit) return h;
  h.hit = true;
  h.t = t;
  h.point = origin + dir * static_cast<double>(t);
  Eigen::Vector3d n(ngx, ngy, ngz);
  n.normalize();
  if (n.dot(dir) > 0) n = -n;
  h.normal = n;
  h.box = geom == box_geom_ ? static_cast<int>(prim / 12) : -1;
  return h;
}

bool SimScene::slipped(const float* o, const float* d, bool hit, unsigned geom, const float* ng,
                       float t_end) const {
  if (hit) return ground_from_below(geom, ng[0], ng[1], ng[2], d[0], d[1], d[2]);
  if (d[2] >= 0) return false;
  // Where the missed ray ends over the grid: at its far limit, where it leaves the grid's
  // rectangle, or where it passes below the lowest vertex, whichever comes first (pulled back
  // 1 mm). Under the surface there = it went through it.
  const double x0 = grid_x0_, y0 = grid_y0_;
  const double x1 = x0 + grid_res_ * static_cast<double>(cell_cols_),
               y1 = y0 + grid_res_ * static_cast<double>(cell_rows_);
  double t = std::min(static_cast<double>(t_end), (z_min_ - o[2]) / static_cast<double>(d[2]));
  if (d[0] != 0) t = std::min(t, ((d[0] > 0 ? x1 : x0) - o[0]) / static_cast<double>(d[0]));
  if (d[1] != 0) t = std::min(t, ((d[1] > 0 ? y1 : y0) - o[1]) / static_cast<double>(d[1]));
  t -= 1e-3;
  if (t <= 0) return false;
  const double col = (o[0] + d[0] * t - x0) / grid_res_, row = (o[1] + d[1] * t - y0) / grid_res_;
  if (!(col >= 0 && row >= 0 && col < static_cast<double>(cell_cols_) &&
        row < static_cast<double>(cell_rows_)))
    return false;
  const auto c = static_cast<std::size_t>(col), r = static_cast<std::size_t>(row);
  if (!complete_cell_[r * cell_cols_ + c]) return false;
  return o[2] + d[2] * t < ground_height(r, c, col - static_cast<double>(c), row - static_cast<double>(r));
}

double SimScene::ground_height(std::size_t r, std::size_t c, double fx, double fy) const {
  // The cell's two triangles (a, b, e) and (a, e, d) share the diagonal a-e.
  const std::size_t vc = cell_cols_ + 1;
  const double za = vertex_z_[r * vc + c], zb = vertex_z_[r * vc + c + 1];
  const double zd = vertex_z_[(r + 1) * vc + c], ze = vertex_z_[(r + 1) * vc + c + 1];
  return fx >= fy ? za + fx * (zb - za) + fy * (ze - zb) : za + fy * (zd - za) + fx * (ze - zd);
}

bool SimScene::recast_nudged(RTCRayHit& rh, float t_near, float t_far) const {
  // Shift the ray's point at distance t sideways by 2e-5 t (0.9 mm at 45 m) in a world direction
  // that is none of the grid's edge directions (0, 45, 90 degrees), so it leaves the vertex or
  // edge it went through; a second direction if that lands on another.
  static constexpr float kShift[2][2] = {{1.91e-5f, 0.59e-5f}, {-0.65e-5f, 1.89e-5f}};  // 17 and 109 degrees
  const float o[3] = {rh.ray.org_x, rh.ray.org_y, rh.ray.org_z};
  for (const auto& shift : kShift) {
    RTCRayHit nudged = rh;
    float d[3] = {rh.ray.dir_x + shift[0], rh.ray.dir_y + shift[1], rh.ray.dir_z};
    const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (float& x : d) x /= len;
    nudged.ray.dir_x = d[0];
    nudged.ray.dir_y = d[1];
    nudged.ray.dir_z = d[2];
    nudged.ray.tnear = t_near;
    nudged.ray.tfar = t_far;
    nudged.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    nudged.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcIntersect1(scene_, &ctx, &nudged);
    const bool hit = nudged.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    const float ng[3] = {nudged.hit.Ng_x, nudged.hit.Ng_y, nudged.hit.Ng_z};
    if (!hit || slipped(o, d, hit, nudged.hit.geomID, ng, t_far)) continue;
    // Keep the original direction: only the hit (distance, surface) comes from the nudged ray.
    nudged.ray.dir_x = rh.ray.dir_x;
    nudged.ray.dir_y = rh.ray.dir_y;
    nudged.ray.dir_z = rh.ray.dir_z;
    rh = nudged;
    recast_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  return false;
}

void SimScene::repair_slips(RTCRayHit16& rh, const int* mask, const float* t_far) const {
  // Cheap pass over all lanes first (vectorisable): only misses going down and ground hits from
  // below can have slipped; most packets have neither.
  bool any = false;
  for (int i = 0; i < 16; ++i) {
    const bool from_below =
        ground_from_below(rh.hit.geomID[i], rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i], rh.ray.dir_x[i],
                          rh.ray.dir_y[i], rh.ray.dir_z[i]);
    const bool hit = rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    any = any || (mask[i] && (hit ? from_below : rh.ray.dir_z[i] < 0));
  }
  if (!any) return;
  for (int i = 0; i < 16; ++i) {
    if (!mask[i]) continue;
    const float o[3] = {rh.ray.org_x[i], rh.ray.org_y[i], rh.ray.org_z[i]};
    const float d[3] = {rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i]};
    const float ng[3] = {rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]};
    if (!slipped(o, d, rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID, rh.hit.geomID[i], ng, t_far[i])) continue;
    RTCRayHit one{};
    one.ray.org_x = o[0];
    one.ray.org_y = o[1];
    one.ray.org_z = o[2];
    one.ray.dir_x = d[0];
    one.ray.dir_y = d[1];
    one.ray.dir_z = d[2];
    one.ray.mask = 0xFFFFFFFFu;
    if (!recast_nudged(one, rh.ray.tnear[i], t_far[i])) continue;
    rh.ray.tfar[i] = one.ray.tfar;
    rh.hit.Ng_x[i] = one.hit.Ng_x;
    rh.hit.Ng_y[i] = one.hit.Ng_y;
    rh.hit.Ng_z[i] = one.hit.Ng_z;
    rh.hit.u[i] = one.hit.u;
    rh.hit.v[i] = one.hit.v;
    rh.hit.geomID[i] = one.hit.geomID;
    rh.hit.primID[i] = one.hit.primID;
  }
}

RayHit SimScene::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_far,
                      double t_near) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  const Eigen::Vector3d o = origin - origin_;
  rh.ray.org_x = static_cast<float>(o.x());
  rh.ray.org_y = static_cast<float>(o.y());
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(dir.x());
  rh.ray.dir_y = static_cast<float>(dir.y());
  rh.ray.dir_z = static_cast<float>(dir.z());
  rh.ray.tnear = static_cast<float>(t_near);
  rh.ray.tfar = static_cast<float>(t_far);
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.Ng_x = rh.hit.Ng_y = rh.hit.Ng_z = 0.0f;
  rtcIntersect1(scene_, &ctx, &rh);
  {
    const float o[3] = {rh.ray.org_x, rh.ray.org_y, rh.ray.org_z},
                d[3] = {rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z};
    const float ng[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
    if (slipped(o, d, rh.hit.geomID != RTC_INVALID_GEOMETRY_ID, rh.hit.geomID, ng, static_cast<float>(t_far)))
      recast_nudged(rh, static_cast<float>(t_near), static_cast<float>(t_far));
  }
  return make_hit(rh.hit.geomID != RTC_INVALID_GEOMETRY_ID, rh.ray.tfar, rh.hit.Ng_x, rh.hit.Ng_y,
                  rh.hit.Ng_z, rh.hit.geomID, rh.hit.primID, origin, dir);
}

void SimScene::cast16(const Eigen::Vector3d& origin, const Eigen::Vector3d* dirs, const bool* valid,
                      double t_far, RayHit* hits) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int mask[16];
  const Eigen::Vector3d o = origin - origin_;
  for (int i = 0; i < 16; ++i) {
    mask[i] = valid[i] ? -1 : 0;
    rh.ray.org_x[i] = static_cast<float>(o.x());
    rh.ray.org_y[i] = static_cast<float>(o.y());
    rh.ray.org_z[i] = static_cast<float>(o.z());
    rh.ray.dir_x[i] = static_cast<float>(dirs[i].x());
    rh.ray.dir_y[i] = static_cast<float>(dirs[i].y());
    rh.ray.dir_z[i] = static_cast<float>(dirs[i].z());
    rh.ray.tnear[i] = 0.0f;
    rh.ray.tfar[i] = static_cast<float>(t_far);
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.Ng_x[i] = rh.hit.Ng_y[i] = rh.hit.Ng_z[i] = 0.0f;  // read by repair_slips on misses too
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(mask, scene_, &ctx, &rh);
  float far[16];
  std::fill(far, far + 16, static_cast<float>(t_far));
  repair_slips(rh, mask, far);
  for (int i = 0; i < 16; ++i)
    hits[i] = valid[i] ? make_hit(rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID, rh.ray.tfar[i], rh.hit.Ng_x[i],
                                  rh.hit.Ng_y[i], rh.hit.Ng_z[i], rh.hit.geomID[i], rh.hit.primID[i], origin,
                                  dirs[i])
                       : RayHit{};
}

namespace {

/// Far limit of a ray from height `oz` along unit `dz` that ends where it leaves the slab
/// [z_min, z_max] (a little beyond, for float rounding), at most `t_far`; <= 0 when the ray
/// never enters the slab.
float slab_exit(float oz, float dz, float z_min, float z_max, float t_far) {
  const float plane = dz > 0 ? z_max : z_min;
  const float t = dz != 0 ? (plane - oz) / dz : t_far;
  return std::min(t_far, t * 1.0001f + 0.01f);
}

}  // namespace

void SimScene::cast16(const Eigen::Vector3d& origin, const float* dir_x, const float* dir_y,
                      const float* dir_z, const bool* valid, float t_far, Hits16& hits) const {
  alignas(64) RTCRayHit16 rh;
  alignas(64) int mask[16];
  alignas(64) float far[16];
  const Eigen::Vector3f o = (origin - origin_).cast<float>();
  bool any = false;
  for (int i = 0; i < 16; ++i) {
    far[i] = rh.ray.tfar[i] = slab_exit(o.z(), dir_z[i], z_min_, z_max_, t_far);
    mask[i] = valid[i] && rh.ray.tfar[i] > 0 ? -1 : 0;
    any = any || mask[i] != 0;
    hits.t[i] = t_far;
    hits.nx[i] = hits.ny[i] = 0;
    hits.nz[i] = 1;
    hits.box[i] = -1;
    hits.hit[i] = false;
  }
  if (!any) return;  // the whole packet looks into the sky
  for (int i = 0; i < 16; ++i) {
    rh.ray.org_x[i] = o.x();
    rh.ray.org_y[i] = o.y();
    rh.ray.org_z[i] = o.z();
    rh.ray.tnear[i] = 0.0f;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.ray.dir_x[i] = dir_x[i];
    rh.ray.dir_y[i] = dir_y[i];
    rh.ray.dir_z[i] = dir_z[i];
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.Ng_x[i] = rh.hit.Ng_y[i] = rh.hit.Ng_z[i] = 0.0f;  // read by repair_slips on misses too
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(mask, scene_, &ctx, &rh);
  repair_slips(rh, mask, far);
  for (int i = 0; i < 16; ++i) {
    if (!mask[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    hits.hit[i] = true;
    hits.t[i] = rh.ray.tfar[i];
    const float gx = rh.hit.Ng_x[i], gy = rh.hit.Ng_y[i], gz = rh.hit.Ng_z[i];
    const float len = std::sqrt(gx * gx + gy * gy + gz * gz);
    // Facing the origin: flip when the normal points along the ray.
    const float s =
        (gx * dir_x[i] + gy * dir_y[i] + gz * dir_z[i] > 0 ? -1.0f : 1.0f) / (len > 0 ? len : 1.0f);
    hits.nx[i] = gx * s;
    hits.ny[i] = gy * s;
    hits.nz[i] = gz * s;
    hits.box[i] = rh.hit.geomID[i] == box_geom_ ? static_cast<int>(rh.hit.primID[i] / 12) : -1;
  }
}

}  // namespace tbv::sim
