#pragma once
// The ground mesh of a log: one triangle mesh in CITY coordinates over the union of the l-inf
// neighbourhoods (city-axis-aligned squares) of the trajectory points that are ray-cast.
//
// Lattice: cell (i, j) is the square [i*c, (i+1)*c] x [j*c, (j+1)*c] (c = cell size), aligned to
// integer multiples of c in city metres. A cell is covered when its interior overlaps the square
// of half side h around some centre, so the square is always covered completely (51 x 51 cells
// for a non-integer centre with h = 25, c = 1).
//
// Heights: vertex (i*c, j*c) takes GroundRaster::height_bilinear there (bilinear between raster
// cell centres; unknown if any of the four cells is). The reference used the nearest-lower 0.3 m
// cell, whose value belongs to the cell centre 0.15 m away in x and y, so its mesh is shifted
// and stair-stepped; bilinear sampling is continuous and unbiased on slopes.
// Where the raster's known ground ends (MeshEdge): a corner whose bilinear height is unknown is
// either left unknown, dropping its cells (the reference), or given the mean of the known raster
// cells near it, so every cell that overlaps known ground is meshed (the default). Never a spike.
//
// Order (deterministic): vertices row-major over the lattice (j ascending, then i ascending),
// only those used by a kept cell; cells in the same order, each as two triangles with the
// reference's diagonal from b to c: for corners a=(i,j), b=(i+1,j), c=(i,j+1), d=(i+1,j+1),
// T1 = (a, b, c) and T2 = (c, b, d), both counter-clockwise seen from above (normals up).
#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

#include "formats/draco_mesh.h"
#include "geometry/triangle_mesh.h"
#include "map/ground_raster.h"

namespace tbv {

/// What a mesh cell with an unknown bilinear corner height becomes (groundmesh.edge).
enum class MeshEdge {
  /// Dropped (the reference: a NaN corner's triangles are never hit). Along every edge of the
  /// known ground up to one cell of it is then never meshed, so never observed.
  drop,
  /// The unknown corner takes the mean height of the known raster cells whose centres lie within
  /// cell_m + half a raster cell of it (l-inf): exactly the cells that can overlap one of the
  /// corner's mesh cells, so every mesh cell overlapping known ground has four heights and is
  /// kept, and no cell is kept farther than that from known ground. Flat, bounded, no spikes.
  extend,
};
std::string to_string(MeshEdge edge);
/// "drop" | "extend"; tbv::Error(where, ...) otherwise.
MeshEdge parse_mesh_edge(const std::string& text, const std::string& where);

struct GroundMeshStats {
  std::size_t cells_covered = 0;   // cells in the union of the neighbourhoods
  std::size_t cells_kept = 0;      // cells with four known corner heights (2 triangles each)
  std::size_t cells_extended = 0;  // of those, cells with a corner height from MeshEdge::extend
  std::size_t cells_unknown() const { return cells_covered - cells_kept; }
};

/// Builds the mesh described above. tbv::Error for a non-positive or non-finite cell size or
/// half extent, a non-finite centre, or a neighbourhood too large for the lattice indices.
/// No centres gives an empty mesh.
TriangleMesh build_ground_mesh(const GroundRaster& raster, const std::vector<Eigen::Vector2d>& centres,
                               double half_extent_m, double cell_m, GroundMeshStats* stats = nullptr,
                               MeshEdge edge = MeshEdge::drop);

/// Puts a lattice ground mesh given in any order (e.g. decoded from edgebreaker Draco, which
/// renumbers vertices and faces, rotates face corners and duplicates non-manifold vertices) back
/// into build_ground_mesh's order: one vertex per lattice point (positions kept as given; of
/// duplicates the first), cells row-major, T1/T2 per cell. tbv::Error(where, ...) when a triangle
/// is not T1 or T2 of a lattice cell with that winding, or a cell lacks one of its triangles.
TriangleMesh canonical_ground_mesh(const TriangleMesh& mesh, double cell_m, const std::string& where);

/// Encodes a mesh from build_ground_mesh with Draco, decodes the bytes, restores the canonical
/// order and checks that the triangles are identical and every vertex is within
/// options.max_error_m; the result carries the measured error. tbv::Error(where, ...) otherwise.
DracoEncoding encode_ground_mesh(const TriangleMesh& mesh, double cell_m, const DracoOptions& options,
                                 const std::string& where);

/// Reads a .drc written by encode_ground_mesh, in canonical order.
TriangleMesh load_ground_mesh(const std::filesystem::path& drc_path, double cell_m);

/// Height queries on a lattice ground mesh (as built above, also after a Draco round trip, in any
/// vertex or triangle order): the height of the mesh triangle above (x, y), NaN where the mesh
/// has no cell. Points on a shared edge belong to the cell whose lower-left corner is
/// (floor(x / c), floor(y / c)).
class GroundMeshHeights {
 public:
  /// tbv::Error when a triangle does not fit the lattice of cell size `cell_m`.
  GroundMeshHeights(const TriangleMesh& mesh, double cell_m);
  double height_at(double x, double y) const;
  std::size_t cells() const { return cells_.size(); }

 private:
  struct Corners {
    double h[4] = {};        // a, b, c, d as in the file comment
    unsigned char seen = 0;  // bit k set when corner k was given
  };
  double cell_m_;
  std::unordered_map<std::uint64_t, Corners> cells_;
};

}  // namespace tbv
