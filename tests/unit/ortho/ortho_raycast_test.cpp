// Casting camera pixels onto synthetic meshes: analytic hit points, nearest hit, hits behind the camera,
// the range limit, ego masks and the per-image hit lists.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "ortho/embree_scene.h"
#include "ortho/ortho_renderer.h"
#include "ortho_fixture.h"

namespace tbv {
namespace {

using namespace ortho_test;

TEST(OrthoRaycast, PixelRayHitsTiltedPlaneWhereTheFormulaSays) {
  // z = z0 + 0.05 (x - x0) + 0.02 (y - y0): a plane, exactly represented by the mesh.
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  auto height = [&](double x, double y) { return kEgo.z() + 0.05 * (x - x0) + 0.02 * (y - y0); };
  TriangleMesh mesh;
  add_plane(mesh, x0 - 30, y0 - 30, x0 + 30, y0 + 30, height);
  const EmbreeScene scene(mesh);
  const PinholeCamera camera = make_camera();
  const SE3 city_SE3_cam = ego_pose(kEgo, 20.0) * camera.ego_SE3_camera();
  const Eigen::Vector3d o = city_SE3_cam.translation();
  const Eigen::Vector3d n(-0.05, -0.02, 1.0);
  const double c = n.dot(Eigen::Vector3d(x0, y0, kEgo.z()));
  int checked = 0;
  for (int row = 60; row < 120; row += 7)
    for (int col = 0; col < 160; col += 13) {
      const Eigen::Vector3d d = city_SE3_cam.rotate(camera.pixel_ray(col, row));
      const double t = (c - n.dot(o)) / n.dot(d);
      ASSERT_GT(t, 0.0);
      const SceneHit hit = scene.intersect(scene.to_local(o), d.cast<float>(), 0.01f, 100.0f);
      ASSERT_TRUE(hit.hit) << col << "," << row;
      EXPECT_TRUE(scene.front_facing(hit.prim, d.cast<float>()));
      const Eigen::Vector3d p = scene.to_city(scene.to_local(o) + hit.t * d.cast<float>());
      EXPECT_LT((p - (o + t * d)).norm(), 1e-3) << col << "," << row << " t=" << t;
      ++checked;
    }
  EXPECT_GT(checked, 50);
}

TEST(OrthoRaycast, PixelRayGoesThroughThePixelCentreWithThePrincipalPoint) {
  const PinholeCamera camera = make_camera();
  // The ray of pixel (cx, cy) rounded is the optical axis up to the sub-pixel offset.
  const Eigen::Vector3d axis = camera.ray_camera(camera.cx(), camera.cy());
  EXPECT_NEAR(axis.x(), 0.0, 1e-12);
  EXPECT_NEAR(axis.y(), 0.0, 1e-12);
  const Eigen::Vector3d r = camera.pixel_ray(10, 20);
  EXPECT_NEAR(r.x() / r.z(), (10 - camera.cx()) / camera.fx(), 1e-12);
  EXPECT_NEAR(r.y() / r.z(), (20 - camera.cy()) / camera.fy(), 1e-12);
}

TEST(OrthoRaycast, NearestHitWinsOverAFartherSurfaceListedFirst) {
  // The lower ground plane comes FIRST in the triangle list; a raised slab 0.5 m above it comes
  // after. The reference's first-in-list rule would take the ground; the nearest hit is the slab.
  TriangleMesh mesh = flat_ground();
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  add_plane(mesh, x0 + 2, y0 - 3, x0 + 8, y0 + 3, [](double, double) { return kEgo.z() + 0.5; });
  const EmbreeScene scene(mesh);
  const Eigen::Vector3d o(x0, y0, kEgo.z() + 1.5);
  const Eigen::Vector3d target(x0 + 5, y0, kEgo.z() + 0.5);
  const Eigen::Vector3d d = (target - o).normalized();
  const SceneHit hit = scene.intersect(scene.to_local(o), d.cast<float>(), 0.01f, 100.0f);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.t, (target - o).norm(), 1e-3);
  EXPECT_GE(hit.prim, flat_ground().triangles.size());  // a slab triangle
}

TEST(OrthoRaycast, HitsBehindTheCameraAreRejected) {
  const TriangleMesh mesh = flat_ground();
  const EmbreeScene scene(mesh);
  // Looking 30 degrees UP: the backward extension of every ray meets the ground.
  const PinholeCamera camera = make_camera(160, 120, 100.0, -45.0);
  const CameraImage image = make_image(camera, ego_pose(), solid(camera, {200, 10, 10}));
  CastStats stats;
  const ImageHits hits = cast_image(mesh, image, nullptr, options(OrthoMode::raycast), small_spec(), &stats);
  EXPECT_EQ(stats.rays, 160u * 120u);
  EXPECT_EQ(stats.hits, 0u);
  EXPECT_TRUE(hits.samples.empty());
  const Eigen::Vector3f o = scene.to_local(kEgo + Eigen::Vector3d(0, 0, 1.5));
  EXPECT_FALSE(scene.intersect(o, Eigen::Vector3f(0.3f, 0.0f, 1.0f).normalized(), 0.01f, 100.0f).hit);
  EXPECT_TRUE(scene.intersect(o, Eigen::Vector3f(0.3f, 0.0f, -1.0f).normalized(), 0.01f, 100.0f).hit);
}

TEST(OrthoRaycast, BackFaceHitsAreDropped) {
  // A camera BELOW the ground looking up sees only back faces.
  const TriangleMesh mesh = flat_ground();
  const PinholeCamera camera = make_camera(160, 120, 100.0, -60.0);
  const CameraImage image =
      make_image(camera, ego_pose(kEgo - Eigen::Vector3d(0, 0, 3.0)), solid(camera, {1, 2, 3}));
  CastStats stats;
  cast_image(mesh, image, nullptr, options(OrthoMode::raycast), small_spec(), &stats);
  EXPECT_GT(stats.back_face, 1000u);
  EXPECT_EQ(stats.hits, 0u);
}

TEST(OrthoRaycast, RaysBeyondMaxRangeAreIgnored) {
  const TriangleMesh mesh = flat_ground(80.0);
  const PinholeCamera camera = make_camera(160, 120, 100.0, 8.0);  // shallow: ground from ~4 m to the horizon
  const CameraImage image = make_image(camera, ego_pose(), solid(camera, {9, 9, 9}));
  BevCanvasSpec spec = small_spec();
  const Eigen::Vector3d centre = (image.city_SE3_camera()).translation();
  auto farthest = [&](double max_range) {
    OrthoOptions o = options(OrthoMode::raycast);
    o.max_range_m = max_range;
    const ImageHits hits = cast_image(mesh, image, nullptr, o, spec, nullptr);
    const BevCanvas canvas(centre.head<2>(), spec);
    double far = 0.0;
    for (std::size_t k = 0; k + 1 < hits.rows.size(); ++k)
      for (std::uint32_t s = hits.rows[k]; s < hits.rows[k + 1]; ++s) {
        const Eigen::Vector2i px =
            lattice_to_pixel(canvas, hits.samples[s].gcol, hits.grow0 + static_cast<int>(k));
        const Eigen::Vector2d xy = canvas.pixel_centre_to_city(px.x(), px.y());
        far = std::max(far, std::hypot((xy - centre.head<2>()).norm(), 1.5));
      }
    return far;
  };
  const double far25 = farthest(25.0);
  EXPECT_LE(far25, 25.0 + 0.03);  // half a BEV pixel diagonal of slack
  EXPECT_GT(far25, 24.0);
  EXPECT_GT(farthest(60.0), 40.0);
}

TEST(OrthoRaycast, MaskedPixelsNeverContribute) {
  const TriangleMesh mesh = flat_ground();
  const PinholeCamera camera = make_camera();
  cv::Mat rgb = solid(camera, {255, 0, 0});
  cv::Mat mask(camera.height(), camera.width(), CV_8U, cv::Scalar(0));
  rgb.rowRange(80, 120).setTo(cv::Scalar(0, 0, 255));  // the "ego body": blue
  mask.rowRange(80, 120).setTo(cv::Scalar(255));
  CameraImage image = make_image(camera, ego_pose(), rgb);
  image.mask = mask;
  CastStats stats;
  const ImageHits hits = cast_image(mesh, image, nullptr, options(OrthoMode::raycast), small_spec(), &stats);
  EXPECT_EQ(stats.masked, 40u * 160u);
  EXPECT_EQ(stats.rays, 80u * 160u);
  ASSERT_FALSE(hits.samples.empty());
  for (const HitSample& s : hits.samples) EXPECT_EQ(s.rgb[2], 0) << "a masked (blue) pixel contributed";
}

TEST(OrthoRaycast, HitListHasOneSamplePerCellSortedByRow) {
  const TriangleMesh mesh = flat_ground();
  const PinholeCamera camera = make_camera(320, 240, 400.0, 60.0);  // steep and sharp: many pixels per cell
  const CameraImage image = make_image(camera, ego_pose(), quadrants(camera));
  CastStats stats;
  const ImageHits hits = cast_image(mesh, image, nullptr, options(OrthoMode::raycast), small_spec(), &stats);
  EXPECT_GT(stats.hits, hits.samples.size());  // de-duplicated
  EXPECT_EQ(stats.cells, hits.samples.size());
  ASSERT_EQ(hits.rows.back(), hits.samples.size());
  for (std::size_t k = 0; k + 1 < hits.rows.size(); ++k)
    for (std::uint32_t s = hits.rows[k] + 1; s < hits.rows[k + 1]; ++s)
      EXPECT_LT(hits.samples[s - 1].gcol, hits.samples[s].gcol);
}

TEST(OrthoRaycast, LatticeCellsAgreeBetweenCanvases) {
  const BevCanvasSpec spec = small_spec();
  const BevCanvas a(Eigen::Vector2d(5000.31, 2000.77), spec), b(Eigen::Vector2d(5003.02, 1998.5), spec);
  const Eigen::Vector2d p(5001.234, 2000.111);
  const Eigen::Vector2i cell = lattice_cell(a, p);
  const Eigen::Vector2i pb = lattice_to_pixel(b, cell.x(), cell.y());
  const cv::Point direct = BevCanvas::pixel_index(b.city_to_pixel(p));
  EXPECT_EQ(pb.x(), direct.x);
  EXPECT_EQ(pb.y(), direct.y);
}

// The cast (the mesh rasterised into the image, then per-pixel hits, merging and per-thread
// de-duplication) against a reference built here one ray at a time: the ray through each pixel
// centre in double, its nearest triangle by a brute-force ray-triangle test over the whole mesh,
// the public lattice_cell() and the documented rule (smallest footprint, ties: the first pixel in
// row-major order).

/// Nearest hit of the ray o + t d (d unit) on `mesh` with t in (tnear, tfar], either face; false
/// when there is none. Moller-Trumbore in double, every triangle.
bool nearest_hit(const TriangleMesh& mesh, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear,
                 double tfar, double& t_hit, std::size_t& prim) {
  bool found = false;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    const Eigen::Vector3d& a = mesh.vertices[mesh.triangles[k][0]];
    const Eigen::Vector3d e1 = mesh.vertices[mesh.triangles[k][1]] - a;
    const Eigen::Vector3d e2 = mesh.vertices[mesh.triangles[k][2]] - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (det == 0.0) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (u < 0.0 || v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) / det;
    if (t <= tnear || t > tfar || (found && t >= t_hit)) continue;
    found = true;
    t_hit = t;
    prim = k;
  }
  return found;
}

/// Casts one image over `height(x, y)` (a 40 x 40 m lattice around the ego) and checks it
/// against the reference; at least `min_cells` cells must be observed.
template <typename Height>
void expect_cast_matches_single_rays(Height height, double pitch_deg, std::size_t min_cells) {
  TriangleMesh mesh;
  const int n = 40;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = kEgo.x() - 20 + i, y = kEgo.y() - 20 + j;
      mesh.vertices.emplace_back(x, y, height(x, y));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto id = [&](int a, int b) { return static_cast<std::uint32_t>(b * (n + 1) + a); };
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      mesh.triangles.push_back({id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
    }
  const PinholeCamera camera = make_camera(203, 150, 180.0, pitch_deg);  // not a multiple of the band height
  cv::Mat rgb(camera.height(), camera.width(), CV_8UC3);
  cv::RNG rng(7);
  rng.fill(rgb, cv::RNG::UNIFORM, 0, 256);
  const CameraImage image = make_image(camera, ego_pose(kEgo, 20.0), rgb);
  const OrthoOptions o = options(OrthoMode::raycast);
  BevCanvasSpec spec = small_spec();
  spec.centre_rule = CentreRule::Snapped;
  CastStats stats;
  const ImageHits hits = cast_image(mesh, image, nullptr, o, spec, &stats);

  const SE3 city_SE3_cam = image.city_SE3_camera();
  const BevCanvas canvas(city_SE3_cam.translation().head<2>(), spec);
  const Eigen::Vector3d origin = city_SE3_cam.translation();
  const double focal = std::sqrt(camera.fx() * camera.fy());
  std::map<std::pair<int, int>, HitSample> expected;
  std::size_t reference_hits = 0;
  for (int row = 0; row < camera.height(); ++row)
    for (int col = 0; col < camera.width(); ++col) {
      const Eigen::Vector3d dir = city_SE3_cam.rotate(camera.pixel_ray(col, row)).normalized();
      double t = 0.0;
      std::size_t prim = 0;
      if (!nearest_hit(mesh, origin, dir, o.min_range_m, o.max_range_m, t, prim)) continue;
      const auto& tri = mesh.triangles[prim];
      const Eigen::Vector3d normal = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                                         .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]])
                                         .normalized();
      if (!(normal.dot(dir) < 0.0)) continue;  // back face: dropped
      ++reference_hits;
      const Eigen::Vector3d city = origin + t * dir;
      const Eigen::Vector2i cell = lattice_cell(canvas, city.head<2>());
      const HitSample sample{
          cell.x(),
          quantise_footprint(pixel_footprint_m(t, std::abs(normal.dot(dir)), focal)),
          {rgb.at<cv::Vec3b>(row, col)[0], rgb.at<cv::Vec3b>(row, col)[1], rgb.at<cv::Vec3b>(row, col)[2]}};
      const auto [it, inserted] = expected.try_emplace({cell.y(), cell.x()}, sample);
      if (!inserted && sample.footprint_q < it->second.footprint_q) it->second = sample;
    }
  // Every ray the reference says hits, hits: a crack between triangles, a wrong face or range
  // rule would change the count.
  EXPECT_EQ(stats.hits, reference_hits);
  ASSERT_GT(expected.size(), min_cells);
  std::map<std::pair<int, int>, HitSample> got;
  for (std::size_t k = 0; k + 1 < hits.rows.size(); ++k)
    for (std::uint32_t i = hits.rows[k]; i < hits.rows[k + 1]; ++i)
      got.try_emplace({hits.grow0 + static_cast<int>(k), hits.samples[i].gcol}, hits.samples[i]);
  ASSERT_EQ(got.size(), hits.samples.size()) << "a cell is listed twice";
  // The two compute the hit point in different (both double) arithmetic: a hit within ~1e-12 m
  // of a cell border, or a footprint at a rounding boundary of its 0.01 mm step, may differ.
  // Nothing else may.
  std::size_t differing = 0;
  for (const auto& [cell, want] : expected) {
    const auto it = got.find(cell);
    if (it == got.end() || it->second.rgb != want.rgb ||
        std::abs(static_cast<int>(it->second.footprint_q) - static_cast<int>(want.footprint_q)) > 1)
      ++differing;
  }
  EXPECT_LE(differing, expected.size() / 1000) << "of " << expected.size() << " cells";
  EXPECT_LE(std::max(got.size(), expected.size()) - std::min(got.size(), expected.size()),
            expected.size() / 1000);
}

TEST(OrthoRaycast, CastEqualsTheSingleRayReference) {
  expect_cast_matches_single_rays(
      [](double x, double y) { return kEgo.z() - 1.5 + 0.2 * std::sin(0.7 * x) * std::cos(0.4 * y); }, 25.0,
      1000);
}

// A level camera (half its rays above the horizon) in a bowl that rises above it: the rays that
// climb still hit the walls, and the triangles beside and behind the camera reach into the image.
TEST(OrthoRaycast, CastKeepsRaysThatClimbToHigherGround) {
  expect_cast_matches_single_rays(
      [](double x, double y) {
        const double r2 = (x - kEgo.x()) * (x - kEgo.x()) + (y - kEgo.y()) * (y - kEgo.y());
        return kEgo.z() - 1.5 + 0.02 * r2;  // 8 m above the ground at 20 m
      },
      0.0, 1000);
}

// Flat ground well below a level camera: the upper half of the image is sky, and the horizon
// (the farthest, most oblique triangles) is cut by the casting range.
TEST(OrthoRaycast, CastFindsOnlyTrueSkyOverFlatGround) {
  expect_cast_matches_single_rays([](double, double) { return kEgo.z() - 1.5; }, 0.0, 100);
}

}  // namespace
}  // namespace tbv
