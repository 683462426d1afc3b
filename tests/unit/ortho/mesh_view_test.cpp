// The mesh rasterised into a camera (ortho/mesh_view.h): distances against the analytic ray-plane
// intersection, no cracks between triangles, triangles that reach behind the camera, the nearest
// of two surfaces, and the range limits.
#include "ortho/mesh_view.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ortho_fixture.h"

namespace tbv {
namespace {

using namespace ortho_test;

/// The nearest surfaces of the whole image.
std::vector<PixelSurface> all_surfaces(const MeshView& view) {
  std::vector<PixelSurface> out(static_cast<std::size_t>(view.width()) *
                                static_cast<std::size_t>(view.height()));
  view.nearest_surfaces(0, view.height(), out.data());
  return out;
}

TEST(MeshView, DistanceIsTheRayPlaneIntersection) {
  // z = z0 + 0.05 (x - x0) + 0.02 (y - y0): a plane, exactly represented by the mesh.
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  TriangleMesh mesh;
  add_plane(mesh, x0 - 30, y0 - 30, x0 + 30, y0 + 30,
            [&](double x, double y) { return kEgo.z() + 0.05 * (x - x0) + 0.02 * (y - y0); });
  const PinholeCamera camera = make_camera();
  const SE3 city_SE3_cam = ego_pose(kEgo, 20.0) * camera.ego_SE3_camera();
  const MeshView view(mesh, camera, city_SE3_cam, 0.01, 100.0);
  const std::vector<PixelSurface> surfaces = all_surfaces(view);
  const Eigen::Vector3d o = city_SE3_cam.translation();
  const Eigen::Vector3d n(-0.05, -0.02, 1.0);
  const double c = n.dot(Eigen::Vector3d(x0, y0, kEgo.z()));
  int checked = 0;
  for (int row = 0; row < camera.height(); ++row)
    for (int col = 0; col < camera.width(); ++col) {
      const Eigen::Vector3d d = city_SE3_cam.rotate(Eigen::Vector3d(view.x(col), view.y(row), 1.0));
      const double t = (c - n.dot(o)) / n.dot(d);  // along (x, y, 1), as PixelSurface::t
      const PixelSurface& s = surfaces[static_cast<std::size_t>(row * camera.width() + col)];
      const Eigen::Vector3d p = o + t * d;
      const double margin = std::max(std::abs(p.x() - x0), std::abs(p.y() - y0));
      if (std::abs(margin - 30.0) < 1e-6) continue;  // on the patch's border: either answer
      if (!(t > 0.0) || t * d.norm() > 100.0 || margin > 30.0) {
        EXPECT_EQ(s.triangle, -1) << col << "," << row;
        continue;
      }
      ASSERT_GE(s.triangle, 0) << col << "," << row;
      EXPECT_NEAR(s.t, t, 1e-9 * t) << col << "," << row;
      ++checked;
    }
  EXPECT_GT(checked, 5000);
}

TEST(MeshView, NoPixelFallsBetweenTrianglesOfAFineIrregularMesh) {
  // A 0.25 m lattice with jittered vertices, seen from above: every pixel centre sees the mesh,
  // also those exactly on a shared edge or vertex (the camera looks straight down the lattice).
  TriangleMesh mesh;
  const int n = 200;
  cv::RNG rng(3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double jitter = (i == 0 || j == 0 || i == n || j == n) ? 0.0 : 0.08;
      mesh.vertices.emplace_back(kEgo.x() - 25 + 0.25 * i + rng.uniform(-jitter, jitter),
                                 kEgo.y() - 25 + 0.25 * j + rng.uniform(-jitter, jitter),
                                 kEgo.z() + rng.uniform(-0.05, 0.05));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto id = [&](int a, int b) { return static_cast<std::uint32_t>(b * (n + 1) + a); };
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      mesh.triangles.push_back({id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
    }
  for (const double pitch : {90.0, 35.0}) {
    const PinholeCamera camera = make_camera(301, 233, 150.0, pitch);
    const MeshView view(mesh, camera,
                        ego_pose(kEgo + Eigen::Vector3d(0.0, 0.0, 8.0)) * camera.ego_SE3_camera(), 0.01,
                        1000.0);
    const std::vector<PixelSurface> s = all_surfaces(view);
    std::size_t seen = 0;
    for (const PixelSurface& p : s) seen += p.triangle >= 0;
    const std::size_t pixels =
        static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height());
    if (pitch == 90.0) {
      EXPECT_EQ(seen, pixels) << "a hole looking straight down";
    }
    EXPECT_GT(seen, pixels / 2) << "pitch " << pitch;
    // Looking obliquely the upper rows are sky; below the horizon there is no hole either: in
    // every column, every pixel below a seen one is seen.
    for (int col = 0; col < camera.width(); ++col) {
      bool seen_above = false;
      for (int row = 0; row < camera.height(); ++row) {
        const bool hit = s[static_cast<std::size_t>(row * camera.width() + col)].triangle >= 0;
        EXPECT_FALSE(seen_above && !hit) << "hole at " << col << "," << row << " pitch " << pitch;
        seen_above = seen_above || hit;
      }
    }
  }
}

TEST(MeshView, ATriangleReachingBehindTheCameraIsSeenWhereItIsInFront) {
  // One large level triangle under the camera, with a vertex far behind it: it crosses the image
  // plane z = 0 of the camera, and only its part in front may be reported.
  const PinholeCamera camera = make_camera(160, 120, 100.0, 20.0);
  const SE3 pose = ego_pose(kEgo) * camera.ego_SE3_camera();
  const Eigen::Vector3d o = pose.translation();
  TriangleMesh mesh;
  const double z = o.z() - 1.5;
  mesh.vertices = {{o.x() - 40, o.y() - 60, z}, {o.x() + 60, o.y(), z}, {o.x() - 40, o.y() + 60, z}};
  mesh.triangles = {{0, 1, 2}};
  const MeshView view(mesh, camera, pose, 0.01, 1000.0);
  ASSERT_EQ(view.triangles().size(), 1u);
  const std::vector<PixelSurface> surfaces = all_surfaces(view);
  std::size_t seen = 0;
  for (int row = 0; row < camera.height(); ++row)
    for (int col = 0; col < camera.width(); ++col) {
      const Eigen::Vector3d d = pose.rotate(Eigen::Vector3d(view.x(col), view.y(row), 1.0));
      const PixelSurface& s = surfaces[static_cast<std::size_t>(row * camera.width() + col)];
      const double t = (z - o.z()) / d.z();
      const Eigen::Vector3d p = o + t * d;
      // Inside the triangle (x >= o.x - 40, |y - o.y| <= (o.x + 60 - x) * 0.6) and in front.
      const bool inside =
          t > 0.0 && p.x() >= o.x() - 40 && std::abs(p.y() - o.y()) <= (o.x() + 60 - p.x()) * 0.6;
      if (std::abs(p.x() - (o.x() - 40)) < 1e-6) continue;  // on an edge: either answer
      EXPECT_EQ(s.triangle >= 0, inside) << col << "," << row;
      if (inside) {
        EXPECT_NEAR(s.t, t, 1e-9 * t);
      }
      seen += s.triangle >= 0;
    }
  EXPECT_GT(seen, 160u * 120u / 4);
}

TEST(MeshView, TheNearestOfTwoSurfacesWinsAndRangeLimitsApply) {
  // Ground, and a slab 0.5 m above it listed AFTER it: where both are in view the slab is nearer.
  TriangleMesh mesh = flat_ground();
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  const std::size_t ground_triangles = mesh.triangles.size();
  add_plane(mesh, x0 - 3, y0 - 3, x0 + 3, y0 + 3, [](double, double) { return kEgo.z() + 0.5; });
  const PinholeCamera camera = make_camera(160, 120, 100.0, 90.0);  // straight down
  const SE3 pose = ego_pose(kEgo + Eigen::Vector3d(0, 0, 3.0)) * camera.ego_SE3_camera();
  const Eigen::Vector3d o = pose.translation();
  const MeshView view(mesh, camera, pose, 0.01, 1000.0);
  const std::vector<PixelSurface> surfaces = all_surfaces(view);
  const PixelSurface& centre = surfaces[static_cast<std::size_t>(std::lround(camera.cy()) * camera.width() +
                                                                 std::lround(camera.cx()))];
  ASSERT_GE(centre.triangle, 0);
  EXPECT_GE(view.triangles()[static_cast<std::size_t>(centre.triangle)].prim, ground_triangles);
  EXPECT_NEAR(centre.t, o.z() - (kEgo.z() + 0.5), 1e-6);
  // tnear beyond the slab: the ground behind it is reported instead. tfar short of both: nothing.
  const MeshView past_slab(mesh, camera, pose, o.z() - kEgo.z() - 0.2, 1000.0);
  const PixelSurface ground = all_surfaces(past_slab)[static_cast<std::size_t>(
      std::lround(camera.cy()) * camera.width() + std::lround(camera.cx()))];
  ASSERT_GE(ground.triangle, 0);
  EXPECT_LT(past_slab.triangles()[static_cast<std::size_t>(ground.triangle)].prim, ground_triangles);
  EXPECT_NEAR(ground.t, o.z() - kEgo.z(), 1e-6);
  const MeshView too_short(mesh, camera, pose, 0.01, 1.0);
  EXPECT_TRUE(too_short.triangles().empty());
}

TEST(MeshView, RowsSplitAnyWayGiveTheSameSurfaces) {
  const TriangleMesh mesh = flat_ground();
  const PinholeCamera camera = make_camera(203, 150, 180.0, 25.0);
  const MeshView view(mesh, camera, ego_pose(kEgo, 20.0) * camera.ego_SE3_camera(), 0.01, 33.3);
  const std::vector<PixelSurface> whole = all_surfaces(view);
  std::vector<PixelSurface> parts(whole.size());
  for (int row0 = 0; row0 < camera.height(); row0 += 7)
    view.nearest_surfaces(row0, std::min(camera.height(), row0 + 7),
                          parts.data() + static_cast<std::ptrdiff_t>(row0) * camera.width());
  for (std::size_t i = 0; i < whole.size(); ++i) {
    ASSERT_EQ(whole[i].triangle, parts[i].triangle) << i;
    ASSERT_EQ(whole[i].t, parts[i].t) << i;
  }
}

}  // namespace
}  // namespace tbv
