#include "ortho/ground_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <set>

#include "core/error.h"
#include "core/files.h"
#include "formats/draco_mesh.h"
#include "test_support.h"

namespace tbv {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A raster of `cells` x `cells` square cells of `cell_m` whose lower-left corner is at city
// (origin, origin); each cell holds height(centre of the cell).
GroundRaster synthetic_raster(std::size_t cells, double cell_m, double origin,
                              const std::function<double(double, double)>& height) {
  std::vector<float> heights(cells * cells);
  for (std::size_t r = 0; r < cells; ++r)
    for (std::size_t c = 0; c < cells; ++c)
      heights[r * cells + c] =
          static_cast<float>(height(origin + (c + 0.5) * cell_m, origin + (r + 0.5) * cell_m));
  const Sim2 city_to_raster(Eigen::Matrix2d::Identity(), Eigen::Vector2d(-origin, -origin), 1.0 / cell_m);
  return GroundRaster(cells, cells, std::move(heights), city_to_raster);
}

double plane(double x, double y) {
  return 0.1 * x + 0.2 * y + 5.0;
}

// The plane on 0.3 m cells (like the real rasters) from -100 m to +125 m in x and y.
GroundRaster plane_raster() {
  return synthetic_raster(750, 0.3, -100.0, plane);
}

double triangle_normal_z(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t) {
  const Eigen::Vector3d e1 = mesh.vertices[t[1]] - mesh.vertices[t[0]];
  const Eigen::Vector3d e2 = mesh.vertices[t[2]] - mesh.vertices[t[0]];
  return e1.cross(e2).z();
}

TEST(GroundMesh, PlaneGivesExactHeightsOnACompleteSquare) {
  const GroundRaster raster = plane_raster();
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(raster, {{10.4, 9.7}}, 25.0, 1.0, &stats);
  // x in [-14.6, 35.4] needs cells -15..35 (51 of them), y in [-15.3, 34.7] cells -16..34.
  EXPECT_EQ(stats.cells_covered, 51u * 51u);
  EXPECT_EQ(stats.cells_kept, 51u * 51u);
  ASSERT_EQ(mesh.triangles.size(), 2u * 51u * 51u);
  ASSERT_EQ(mesh.vertices.size(), 52u * 52u);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    EXPECT_EQ(v.x(), std::round(v.x()));  // on the integer-metre lattice
    EXPECT_EQ(v.y(), std::round(v.y()));
    EXPECT_NEAR(v.z(), plane(v.x(), v.y()), 1e-5);  // bilinear is exact on a plane (float cells)
  }
  // Row-major order: y outer, x inner.
  EXPECT_EQ(mesh.vertices[0].head<2>(), Eigen::Vector2d(-15, -16));
  EXPECT_EQ(mesh.vertices[1].head<2>(), Eigen::Vector2d(-14, -16));
  EXPECT_EQ(mesh.vertices[52].head<2>(), Eigen::Vector2d(-15, -15));
  EXPECT_EQ(mesh.vertices.back().head<2>(), Eigen::Vector2d(36, 35));
  // The reference's diagonal: T1 = (a, b, c), T2 = (c, b, d), both facing up.
  EXPECT_EQ(mesh.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 52}));
  EXPECT_EQ(mesh.triangles[1], (std::array<std::uint32_t, 3>{52, 1, 53}));
  EXPECT_EQ(mesh.triangles[2], (std::array<std::uint32_t, 3>{1, 2, 53}));
  for (const auto& t : mesh.triangles) EXPECT_GT(triangle_normal_z(mesh, t), 0.0);
}

TEST(GroundMesh, EveryPointOfTheSquareIsCoveredAndInterpolatedExactly) {
  const Eigen::Vector2d centre(10.4, 9.7);
  const GroundMeshHeights heights(build_ground_mesh(plane_raster(), {centre}, 25.0, 1.0), 1.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> offset(-25.0, 25.0);
  for (int k = 0; k < 2000; ++k) {
    const double x = centre.x() + offset(rng), y = centre.y() + offset(rng);
    EXPECT_NEAR(heights.height_at(x, y), plane(x, y), 1e-5) << x << ", " << y;
  }
  // The corners of the square itself.
  for (const double sx : {-25.0, 25.0})
    for (const double sy : {-25.0, 25.0})
      EXPECT_NEAR(heights.height_at(centre.x() + sx, centre.y() + sy),
                  plane(centre.x() + sx, centre.y() + sy), 1e-5);
  EXPECT_TRUE(std::isnan(heights.height_at(centre.x() + 27.0, centre.y())));
}

TEST(GroundMesh, IntegerCentreNeedsExactlyFiftyCellsPerAxis) {
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {{10.0, -3.0}}, 25.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 50u * 50u);
  EXPECT_EQ(mesh.triangles.size(), 5000u);
  EXPECT_EQ(mesh.vertices.front().head<2>(), Eigen::Vector2d(-15, -28));
  EXPECT_EQ(mesh.vertices.back().head<2>(), Eigen::Vector2d(35, 22));
}

TEST(GroundMesh, UnionOfNeighbourhoodsSharesVerticesAndIgnoresCentreOrder) {
  const GroundRaster raster = plane_raster();
  GroundMeshStats stats;
  // Overlapping squares: x cells -25..35 (61), y cells -25..25 (51).
  const TriangleMesh mesh = build_ground_mesh(raster, {{0.5, 0.5}, {10.5, 0.5}}, 25.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 61u * 51u);
  EXPECT_EQ(mesh.vertices.size(), 62u * 52u);  // shared, not duplicated
  EXPECT_EQ(build_ground_mesh(raster, {{10.5, 0.5}, {0.5, 0.5}, {10.5, 0.5}}, 25.0, 1.0), mesh);
  // Disjoint squares: two separate 51 x 51 blocks.
  build_ground_mesh(raster, {{0.5, 0.5}, {70.5, 0.5}}, 25.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 2u * 51u * 51u);
  // An L-shaped union: the cells of both squares once each.
  build_ground_mesh(raster, {{0.5, 0.5}, {20.5, 30.5}}, 25.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 2u * 51u * 51u - 31u * 21u);
}

// A flat 7 m raster of 0.5 m cells from -5 m with a 4 x 2 block of NaN cells (rows 16-17,
// columns 20-23): vertex x = i reads raster columns 2i+9 and 2i+10 (same for rows).
GroundRaster raster_with_nan_block() {
  const GroundRaster flat = synthetic_raster(60, 0.5, -5.0, [](double, double) { return 7.0; });
  std::vector<float> heights = flat.heights();
  for (std::size_t r = 16; r <= 17; ++r)
    for (std::size_t c = 20; c <= 23; ++c) heights[r * 60 + c] = std::numeric_limits<float>::quiet_NaN();
  return GroundRaster(60, 60, heights, flat.city_to_raster());
}

TEST(GroundMesh, NanBlockDropsExactlyTheCellsTouchingIt) {
  const GroundRaster raster = raster_with_nan_block();
  // So vertices x in {5, 6, 7}, y in {3, 4} are unknown, and cells i in 4..7, j in 2..4 touch them.
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(raster, {{10.0, 10.0}}, 10.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 400u);
  EXPECT_EQ(stats.cells_unknown(), 12u);
  EXPECT_EQ(mesh.triangles.size(), 2u * 388u);
  EXPECT_EQ(mesh.vertices.size(), 441u - 6u);  // the six unknown vertices are used by no cell
  for (const Eigen::Vector3d& v : mesh.vertices) EXPECT_EQ(v.z(), 7.0);  // no spikes, no NaN
  const GroundMeshHeights lookup(mesh, 1.0);
  for (int j = 0; j < 20; ++j)
    for (int i = 0; i < 20; ++i) {
      const bool dropped = i >= 4 && i <= 7 && j >= 2 && j <= 4;
      EXPECT_EQ(std::isnan(lookup.height_at(i + 0.5, j + 0.5)), dropped) << i << ", " << j;
    }
}

TEST(GroundMesh, CellsOutsideTheRasterAreDropped) {
  // The raster covers [-100, 125): a square reaching past its edge keeps only the inside cells.
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {{120.0, 0.0}}, 10.0, 1.0, &stats);
  EXPECT_EQ(stats.cells_covered, 400u);
  for (const Eigen::Vector3d& v : mesh.vertices) EXPECT_LT(v.x(), 125.0);
  EXPECT_GT(stats.cells_kept, 0u);
  EXPECT_LT(stats.cells_kept, 400u);
}

TEST(GroundMesh, ExtendedEdgeMeshesEveryCellTouchingTheNanBlock) {
  // The raster of NanBlockDropsExactlyTheCellsTouchingIt: with MeshEdge::extend the six unknown
  // vertices take the mean of the known cells near them (all 7 m), so no cell is dropped.
  const GroundRaster raster = raster_with_nan_block();
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(raster, {{10.0, 10.0}}, 10.0, 1.0, &stats, MeshEdge::extend);
  EXPECT_EQ(stats.cells_kept, 400u);
  EXPECT_EQ(stats.cells_extended, 12u);  // the twelve cells the drop rule loses
  EXPECT_EQ(mesh.triangles.size(), 2u * 400u);
  for (const Eigen::Vector3d& v : mesh.vertices) EXPECT_EQ(v.z(), 7.0);
}

TEST(GroundMesh, ExtendedEdgeCoversTheRasterToItsEdgeAndNoFurther) {
  // The plane raster ends at x = 125 (0.3 m cells). Drop keeps only cells whose corners have
  // bilinear heights (x <= 124.85); extend keeps every cell overlapping the raster, the last
  // corner taking the mean of the known cells within 1 m + 0.15 m, and nothing beyond reach.
  GroundMeshStats dropped, extended;
  build_ground_mesh(plane_raster(), {{120.5, 0.5}}, 10.0, 1.0, &dropped, MeshEdge::drop);
  const TriangleMesh mesh =
      build_ground_mesh(plane_raster(), {{120.5, 0.5}}, 10.0, 1.0, &extended, MeshEdge::extend);
  EXPECT_EQ(dropped.cells_kept, 21u * 14u);  // i = 110..123, j = -10..10
  EXPECT_EQ(extended.cells_kept,
            21u * 15u);  // i = 110..124: [124, 125] overlaps the raster; [125, 126] only touches it
  EXPECT_EQ(extended.cells_extended, 21u);
  const GroundMeshHeights lookup(mesh, 1.0);
  for (int j = -10; j <= 10; ++j) {
    EXPECT_NEAR(lookup.height_at(124.9, j + 0.5), plane(124.9, j + 0.5), 0.1)
        << j;                                                        // flat beyond the last centre
    EXPECT_TRUE(std::isnan(lookup.height_at(125.5, j + 0.5))) << j;  // past it: no mesh
  }
  for (const Eigen::Vector3d& v : mesh.vertices) {
    EXPECT_LE(v.x(), 125.0);
    if (v.x() < 125.0) {
      EXPECT_NEAR(v.z(), plane(v.x(), v.y()), 1e-5);  // known corners stay bilinear
    }
  }
  EXPECT_EQ(parse_mesh_edge("extend", "c"), MeshEdge::extend);
  EXPECT_EQ(to_string(parse_mesh_edge("drop", "c")), "drop");
  EXPECT_THROW(parse_mesh_edge("grow", "c"), Error);
}

TEST(GroundMesh, BadArgumentsAreErrors) {
  const GroundRaster raster = plane_raster();
  EXPECT_THROW(build_ground_mesh(raster, {{0, 0}}, 25.0, 0.0), Error);
  EXPECT_THROW(build_ground_mesh(raster, {{0, 0}}, -1.0, 1.0), Error);
  EXPECT_THROW(build_ground_mesh(raster, {{kNaN, 0}}, 25.0, 1.0), Error);
  EXPECT_THROW(build_ground_mesh(raster, {{1e12, 0}}, 25.0, 1.0), Error);
  EXPECT_TRUE(build_ground_mesh(raster, {}, 25.0, 1.0).empty());
}

// The same mesh with the vertex numbering and the triangle order reversed and every triangle's
// corners rotated once (winding kept): what an edgebreaker decoder may hand back.
TriangleMesh scrambled(const TriangleMesh& mesh) {
  TriangleMesh out;
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  out.vertices.assign(mesh.vertices.rbegin(), mesh.vertices.rend());
  for (auto it = mesh.triangles.rbegin(); it != mesh.triangles.rend(); ++it)
    out.triangles.push_back({n - 1 - (*it)[1], n - 1 - (*it)[2], n - 1 - (*it)[0]});
  return out;
}

TEST(GroundMeshHeights, IndependentOfOrderAndSurvivesDracoRoundTrip) {
  const Eigen::Vector2d centre(3.3, -7.8);
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {centre}, 25.0, 1.0);
  const TriangleMesh decoded =
      decode_draco_mesh(encode_draco_mesh(mesh, DracoOptions{}, "plane").bytes, "plane");
  const GroundMeshHeights a(mesh, 1.0), b(scrambled(mesh), 1.0), c(decoded, 1.0);
  EXPECT_EQ(a.cells(), 51u * 51u);
  EXPECT_EQ(b.cells(), a.cells());
  EXPECT_EQ(c.cells(), a.cells());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> offset(-24.9, 24.9);
  for (int k = 0; k < 500; ++k) {
    const double x = centre.x() + offset(rng), y = centre.y() + offset(rng);
    EXPECT_EQ(b.height_at(x, y), a.height_at(x, y));
    EXPECT_NEAR(c.height_at(x, y), a.height_at(x, y), 0.005);
  }
}

TEST(CanonicalGroundMesh, RestoresTheBuildOrderFromAnyOrder) {
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {{3.3, -7.8}}, 25.0, 1.0);
  EXPECT_EQ(canonical_ground_mesh(mesh, 1.0, "m"), mesh);
  EXPECT_EQ(canonical_ground_mesh(scrambled(mesh), 1.0, "m"), mesh);
}

TEST(CanonicalGroundMesh, RejectsMeshesThatAreNotLatticeCells) {
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {{0.5, 0.5}}, 3.0, 1.0);
  TriangleMesh half = mesh;
  half.triangles.pop_back();  // a cell without its T2
  EXPECT_THROW(canonical_ground_mesh(half, 1.0, "m"), Error);
  TriangleMesh flipped = mesh;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);  // wrong winding
  EXPECT_THROW(canonical_ground_mesh(flipped, 1.0, "m"), Error);
  TriangleMesh other_diagonal = mesh;
  other_diagonal.triangles[0] = {mesh.triangles[1][2], mesh.triangles[0][2],
                                 mesh.triangles[0][0]};  // (d, c, a)
  EXPECT_THROW(canonical_ground_mesh(other_diagonal, 1.0, "m"), Error);
  TriangleMesh twice = mesh;
  twice.triangles.push_back(mesh.triangles[0]);
  EXPECT_THROW(canonical_ground_mesh(twice, 1.0, "m"), Error);
  EXPECT_THROW(canonical_ground_mesh(mesh, 2.0, "m"), Error);  // 1 m cells are not 2 m cells
}

TEST(EncodeGroundMesh, EdgebreakerRoundTripIsExactInCanonicalOrderEvenWhenNonManifold) {
  // A checkerboard of cells: every inner vertex is shared by two cells touching only at it,
  // which edgebreaker duplicates; the canonical order merges the copies again.
  const TriangleMesh full = build_ground_mesh(plane_raster(), {{10.0, 10.0}}, 10.0, 1.0);
  TriangleMesh board;
  board.vertices = full.vertices;
  for (std::size_t cell = 0; cell < full.triangles.size() / 2; ++cell)
    if (((cell % 20) + (cell / 20)) % 2 == 0) {
      board.triangles.push_back(full.triangles[2 * cell]);
      board.triangles.push_back(full.triangles[2 * cell + 1]);
    }
  board = canonical_ground_mesh(board, 1.0, "board");
  ASSERT_EQ(board.triangles.size(), 400u);
  for (const DracoMethod method : {DracoMethod::edgebreaker, DracoMethod::sequential}) {
    DracoOptions options;
    options.method = method;
    const DracoEncoding encoding = encode_ground_mesh(board, 1.0, options, "board");
    EXPECT_LT(encoding.max_error_m, 0.005);
    EXPECT_GT(encoding.max_error_m, 0.0);
    const TriangleMesh decoded = canonical_ground_mesh(decode_draco_mesh(encoding.bytes, "b"), 1.0, "b");
    EXPECT_EQ(decoded.triangles, board.triangles);
    EXPECT_EQ(decoded.vertices.size(), board.vertices.size());
  }
}

TEST(EncodeGroundMesh, TooFewBitsAreRefusedAndFilesLoadInCanonicalOrder) {
  const TriangleMesh mesh = build_ground_mesh(plane_raster(), {{3.3, -7.8}}, 25.0, 1.0);
  DracoOptions coarse;
  coarse.position_bits = 9;  // 51 m / 511 / 2 ~ 5 cm
  EXPECT_THROW(encode_ground_mesh(mesh, 1.0, coarse, "coarse"), Error);
  testing::ScratchDir dir;
  const DracoEncoding encoding = encode_ground_mesh(mesh, 1.0, DracoOptions{}, "m");
  EXPECT_EQ(encoding.position_bits, 15);  // 51 m box at 5 mm: sqrt(3) * 51 / 0.005 = 17667 steps
  write_file_atomic(dir / "mesh.drc", encoding.bytes);
  const TriangleMesh loaded = load_ground_mesh(dir / "mesh.drc", 1.0);
  EXPECT_EQ(loaded.triangles, mesh.triangles);
  EXPECT_DOUBLE_EQ(max_vertex_distance(mesh, loaded, "m"), encoding.max_error_m);
  write_file_atomic(dir / "bad.drc", encoding.bytes.substr(0, 40));
  EXPECT_THROW(load_ground_mesh(dir / "bad.drc", 1.0), Error);
}

TEST(GroundMesh, RealRasterAroundTheFirstPose) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const auto map_dir = data / "av2_sensor" / testing::kSampleLogId / "map";
  const std::string id = testing::kSampleLogId;
  const GroundRaster raster = GroundRaster::load(map_dir / (id + "_ground_height_surface____PIT.npy"),
                                                 map_dir / (id + "___img_Sim2_city.json"));
  const Eigen::Vector2d pose(5172.668216028519, 2419.102799750701);
  GroundMeshStats stats;
  const TriangleMesh mesh = build_ground_mesh(raster, {pose}, 25.0, 1.0, &stats);
  // A non-integer centre needs 51 x 51 cells to cover the whole +-25 m square.
  EXPECT_EQ(stats.cells_covered, 51u * 51u);
  EXPECT_LE(mesh.triangles.size(), 2u * 51u * 51u);
  EXPECT_GT(mesh.triangles.size(), 1000u);
  EXPECT_EQ(mesh.triangles.size(), 2 * stats.cells_kept);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    ASSERT_TRUE(v.allFinite());
    EXPECT_NEAR(v.z(), raster.height_bilinear(v.x(), v.y()), 0.1);
    EXPECT_GT(v.z(), 42.0);  // the Pittsburgh raster spans 42.75 .. 79.8 m
    EXPECT_LT(v.z(), 80.0);
  }
  // Under the ego: the stored (nearest-lower) height is 66.5625 m; the mesh agrees to a few cm.
  const GroundMeshHeights heights(mesh, 1.0);
  EXPECT_NEAR(heights.height_at(pose.x(), pose.y()), 66.5625, 0.1);

  const DracoEncoding encoding = encode_ground_mesh(mesh, 1.0, DracoOptions{}, "real");
  const TriangleMesh decoded = canonical_ground_mesh(decode_draco_mesh(encoding.bytes, "real"), 1.0, "real");
  EXPECT_EQ(decoded.triangles, mesh.triangles);
  ASSERT_EQ(decoded.vertices.size(), mesh.vertices.size());
  double worst = 0;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    worst = std::max(worst, (decoded.vertices[i] - mesh.vertices[i]).norm());
  EXPECT_LT(worst, 0.005);
  RecordProperty("triangles", static_cast<int>(mesh.triangles.size()));
  RecordProperty("drc_bytes", static_cast<int>(encoding.bytes.size()));
  std::printf("real mesh: %zu vertices, %zu triangles, %zu B at %d bits, max error %.3f mm\n",
              mesh.vertices.size(), mesh.triangles.size(), encoding.bytes.size(), encoding.position_bits,
              worst * 1000);
}

}  // namespace
}  // namespace tbv
