#include "ortho/ground_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "core/error.h"
#include "core/files.h"

namespace tbv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Lattice indices stay within int32 so that a cell key packs into 64 bits.
constexpr double kMaxLatticeIndex = 1 << 30;

struct CellSpan {
  std::int64_t first = 0, last = 0;  // inclusive cell indices along one axis
};

/// Cells whose interior overlaps [centre - h, centre + h] along one axis.
CellSpan overlapping_cells(double centre, double half_extent_m, double cell_m) {
  const double low = std::floor((centre - half_extent_m) / cell_m);
  const double high = std::ceil((centre + half_extent_m) / cell_m) - 1;
  TBV_CHECK(std::abs(low) < kMaxLatticeIndex && std::abs(high) < kMaxLatticeIndex, "ground mesh",
            "centre {} is too far from the city origin for {} m cells", centre, cell_m);
  return {static_cast<std::int64_t>(low), static_cast<std::int64_t>(high)};
}

/// Row j -> the covered cells of that row, as sorted, disjoint, non-adjacent spans.
using CoveredRows = std::map<std::int64_t, std::vector<CellSpan>>;

CoveredRows covered_rows(const std::vector<Eigen::Vector2d>& centres, double half_extent_m, double cell_m) {
  CoveredRows rows;
  for (const Eigen::Vector2d& centre : centres) {
    TBV_CHECK(centre.allFinite(), "ground mesh", "centre ({}, {}) is not finite", centre.x(), centre.y());
    const CellSpan columns = overlapping_cells(centre.x(), half_extent_m, cell_m);
    const CellSpan row_span = overlapping_cells(centre.y(), half_extent_m, cell_m);
    for (std::int64_t j = row_span.first; j <= row_span.last; ++j) rows[j].push_back(columns);
  }
  for (auto& [j, spans] : rows) {
    std::sort(spans.begin(), spans.end(),
              [](const CellSpan& a, const CellSpan& b) { return a.first < b.first; });
    std::vector<CellSpan> merged;
    for (const CellSpan& span : spans) {
      if (!merged.empty() && span.first <= merged.back().last + 1)
        merged.back().last = std::max(merged.back().last, span.last);
      else
        merged.push_back(span);
    }
    spans = std::move(merged);
  }
  return rows;
}

/// MeshEdge::extend's height at an unknown corner (x, y): the mean of the known raster cells
/// whose centres are closer than radius_m to it (l-inf, city metres), NaN when there are none. Cells
/// are visited in row-major order, so the sum is the same on every run.
double mean_of_known_cells_near(const GroundRaster& raster, double x, double y, double radius_m) {
  const Sim2& to_raster = raster.city_to_raster();
  double u_low = kInfinity, u_high = -kInfinity, v_low = kInfinity, v_high = -kInfinity;
  for (const double dx : {-radius_m, radius_m})
    for (const double dy : {-radius_m, radius_m}) {
      const Eigen::Vector2d uv = to_raster.apply(Eigen::Vector2d(x + dx, y + dy));
      u_low = std::min(u_low, uv.x()), u_high = std::max(u_high, uv.x());
      v_low = std::min(v_low, uv.y()), v_high = std::max(v_high, uv.y());
    }
  // Cell (row, col) has its centre at raster (col + 0.5, row + 0.5).
  const auto first = [](double low, std::size_t size) {
    return static_cast<std::int64_t>(std::clamp(std::floor(low - 0.5), 0.0, static_cast<double>(size)));
  };
  const auto last = [](double high, std::size_t size) {
    return static_cast<std::int64_t>(std::clamp(std::ceil(high - 0.5), -1.0, static_cast<double>(size) - 1));
  };
  double sum = 0;
  std::size_t known = 0;
  for (std::int64_t row = first(v_low, raster.rows()); row <= last(v_high, raster.rows()); ++row)
    for (std::int64_t col = first(u_low, raster.cols()); col <= last(u_high, raster.cols()); ++col) {
      const float h = raster.cell(row, col);
      if (!std::isfinite(h)) continue;
      const Eigen::Vector2d centre = to_raster.apply_inverse(Eigen::Vector2d(col + 0.5, row + 0.5));
      if (std::max(std::abs(centre.x() - x), std::abs(centre.y() - y)) >= radius_m) continue;
      sum += h;
      ++known;
    }
  return known ? sum / static_cast<double>(known) : kNaN;
}

/// Height of lattice point (i, j) and whether it came from the edge rule.
struct LatticeHeight {
  double z = kNaN;
  bool extended = false;
};

class LatticeHeights {
 public:
  LatticeHeights(const GroundRaster& raster, double cell_m, MeshEdge edge)
      : raster_(raster),
        cell_m_(cell_m),
        edge_(edge),
        // A raster cell overlapping a mesh cell has its centre within cell_m + half a raster
        // cell of each of the mesh cell's corners. Cells that only touch along an edge do not
        // overlap: the micrometre keeps that verdict independent of rounding.
        reach_m_(cell_m + 0.5 / raster.city_to_raster().scale() - 1e-6) {}

  LatticeHeight at(std::int64_t i, std::int64_t j) const {
    const double x = static_cast<double>(i) * cell_m_, y = static_cast<double>(j) * cell_m_;
    const double z = raster_.height_bilinear(x, y);
    if (std::isfinite(z) || edge_ == MeshEdge::drop) return {z, false};
    const double extended = mean_of_known_cells_near(raster_, x, y, reach_m_);
    return {extended, std::isfinite(extended)};
  }

 private:
  const GroundRaster& raster_;
  double cell_m_;
  MeshEdge edge_;
  double reach_m_;
};

/// Row j -> the i of every covered cell of row j whose four corner heights are known.
using KeptCells = std::map<std::int64_t, std::vector<std::int64_t>>;

KeptCells kept_cells(const LatticeHeights& heights, const CoveredRows& rows, GroundMeshStats& stats) {
  KeptCells kept;
  for (const auto& [j, spans] : rows) {
    std::vector<std::int64_t>& row = kept[j];
    for (const CellSpan& span : spans) {
      for (std::int64_t i = span.first; i <= span.last; ++i) {
        ++stats.cells_covered;
        bool known = true, extended = false;
        for (const auto& [di, dj] : {std::pair{0, 0}, {1, 0}, {0, 1}, {1, 1}}) {
          const LatticeHeight corner = heights.at(i + di, j + dj);
          known = known && std::isfinite(corner.z);
          extended = extended || corner.extended;
        }
        if (!known) continue;
        row.push_back(i);
        stats.cells_extended += extended;
      }
    }
    stats.cells_kept += row.size();
  }
  return kept;
}

/// One lattice row of vertices: the sorted i of its vertices, numbered from `first_index`.
struct VertexRow {
  std::vector<std::int64_t> columns;
  std::uint32_t first_index = 0;

  std::uint32_t index_of(std::int64_t i) const {
    const auto it = std::lower_bound(columns.begin(), columns.end(), i);
    return first_index + static_cast<std::uint32_t>(it - columns.begin());
  }
};

/// The mesh of the given cells in the canonical order (file comment of ground_mesh.h); the
/// position of lattice point (i, j) comes from `position(i, j)`.
template <typename PositionOf>
TriangleMesh mesh_from_cells(const KeptCells& kept, const PositionOf& position) {
  std::map<std::int64_t, VertexRow> rows;
  for (const auto& [j, cells] : kept)
    for (const std::int64_t i : cells)
      for (const std::int64_t dj : {0, 1}) {
        std::vector<std::int64_t>& columns = rows[j + dj].columns;
        columns.push_back(i);
        columns.push_back(i + 1);
      }
  TriangleMesh mesh;
  for (auto& [j, row] : rows) {
    std::sort(row.columns.begin(), row.columns.end());
    row.columns.erase(std::unique(row.columns.begin(), row.columns.end()), row.columns.end());
    TBV_CHECK(mesh.vertices.size() + row.columns.size() < std::numeric_limits<std::uint32_t>::max(),
              "ground mesh", "more than 2^32 vertices");
    row.first_index = static_cast<std::uint32_t>(mesh.vertices.size());
    for (const std::int64_t i : row.columns) mesh.vertices.push_back(position(i, j));
  }
  for (const auto& [j, cells] : kept) {
    if (cells.empty()) continue;
    const VertexRow& lower = rows.at(j);
    const VertexRow& upper = rows.at(j + 1);
    for (const std::int64_t i : cells) {
      const std::uint32_t a = lower.index_of(i), b = lower.index_of(i + 1);
      const std::uint32_t c = upper.index_of(i), d = upper.index_of(i + 1);
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({c, b, d});
    }
  }
  return mesh;
}

std::uint64_t cell_key(std::int64_t i, std::int64_t j) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
         static_cast<std::uint64_t>(static_cast<std::uint32_t>(j));
}

/// Nearest lattice index of a coordinate known to lie on the lattice (up to Draco's error).
std::int64_t lattice_index(double coordinate, double cell_m, const std::string& where) {
  const double index = std::round(coordinate / cell_m);
  TBV_CHECK(std::abs(index) < kMaxLatticeIndex, where, "coordinate {} is off the lattice range", coordinate);
  return static_cast<std::int64_t>(index);
}

/// A triangle's cell (lower-left lattice point) and its corners as a=0, b=1, c=2, d=3.
struct CellTriangle {
  std::int64_t i = 0, j = 0;
  std::array<int, 3> corners{};
  std::array<std::int64_t, 3> ci{}, cj{};  // lattice point of each corner
};

CellTriangle cell_triangle(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& triangle,
                           double cell_m, const std::string& where) {
  CellTriangle t;
  for (int k = 0; k < 3; ++k) {
    t.ci[k] = lattice_index(mesh.vertices[triangle[k]].x(), cell_m, where);
    t.cj[k] = lattice_index(mesh.vertices[triangle[k]].y(), cell_m, where);
  }
  t.i = *std::min_element(t.ci.begin(), t.ci.end());
  t.j = *std::min_element(t.cj.begin(), t.cj.end());
  for (int k = 0; k < 3; ++k) {
    const std::int64_t di = t.ci[k] - t.i, dj = t.cj[k] - t.j;
    TBV_CHECK(di <= 1 && dj <= 1, where, "a triangle spans more than one {} m cell", cell_m);
    t.corners[k] = static_cast<int>(2 * dj + di);
  }
  return t;
}

/// 1 for T1 = (a, b, c), 2 for T2 = (c, b, d), each in any rotation; 0 for anything else.
int which_cell_triangle(const std::array<int, 3>& corners) {
  for (int r = 0; r < 3; ++r) {
    const std::array<int, 3> rotated = {corners[r], corners[(r + 1) % 3], corners[(r + 2) % 3]};
    if (rotated == std::array<int, 3>{0, 1, 2}) return 1;
    if (rotated == std::array<int, 3>{2, 1, 3}) return 2;
  }
  return 0;
}

}  // namespace

std::string to_string(MeshEdge edge) {
  return edge == MeshEdge::drop ? "drop" : "extend";
}

MeshEdge parse_mesh_edge(const std::string& text, const std::string& where) {
  if (text == "drop") return MeshEdge::drop;
  if (text == "extend") return MeshEdge::extend;
  fail(where, "groundmesh.edge must be drop or extend, got '{}'", text);
}

TriangleMesh build_ground_mesh(const GroundRaster& raster, const std::vector<Eigen::Vector2d>& centres,
                               double half_extent_m, double cell_m, GroundMeshStats* stats, MeshEdge edge) {
  TBV_CHECK(std::isfinite(cell_m) && cell_m > 0, "ground mesh", "cell size must be > 0 m, got {}", cell_m);
  TBV_CHECK(std::isfinite(half_extent_m) && half_extent_m > 0, "ground mesh",
            "neighbourhood half extent must be > 0 m, got {}", half_extent_m);
  GroundMeshStats counts;
  const LatticeHeights heights(raster, cell_m, edge);
  const KeptCells kept = kept_cells(heights, covered_rows(centres, half_extent_m, cell_m), counts);
  TriangleMesh mesh = mesh_from_cells(kept, [&](std::int64_t i, std::int64_t j) {
    return Eigen::Vector3d(static_cast<double>(i) * cell_m, static_cast<double>(j) * cell_m,
                           heights.at(i, j).z);
  });
  if (stats) *stats = counts;
  return mesh;
}

TriangleMesh canonical_ground_mesh(const TriangleMesh& mesh, double cell_m, const std::string& where) {
  TBV_CHECK(std::isfinite(cell_m) && cell_m > 0, where, "cell size must be > 0 m, got {}", cell_m);
  TBV_CHECK(has_valid_indices(mesh), where, "a triangle refers to a vertex that does not exist");
  std::map<std::pair<std::int64_t, std::int64_t>, Eigen::Vector3d> points;  // (j, i) -> first copy
  std::map<std::pair<std::int64_t, std::int64_t>, int> cells;               // (j, i) -> T1 bit | T2 bit
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const CellTriangle t = cell_triangle(mesh, mesh.triangles[f], cell_m, where);
    const int which = which_cell_triangle(t.corners);
    TBV_CHECK(which != 0, where, "triangle {} is not one of the two triangles of lattice cell ({}, {})", f,
              t.i, t.j);
    int& seen = cells[{t.j, t.i}];
    TBV_CHECK((seen & which) == 0, where, "lattice cell ({}, {}) has a triangle twice", t.i, t.j);
    seen |= which;
    for (int k = 0; k < 3; ++k) points.try_emplace({t.cj[k], t.ci[k]}, mesh.vertices[mesh.triangles[f][k]]);
  }
  KeptCells kept;
  for (const auto& [cell, seen] : cells) {
    TBV_CHECK(seen == 3, where, "lattice cell ({}, {}) has only one of its two triangles", cell.second,
              cell.first);
    kept[cell.first].push_back(cell.second);  // (j, i) order: rows ascending, i ascending
  }
  return mesh_from_cells(kept, [&](std::int64_t i, std::int64_t j) { return points.at({j, i}); });
}

DracoEncoding encode_ground_mesh(const TriangleMesh& mesh, double cell_m, const DracoOptions& options,
                                 const std::string& where) {
  DracoEncoding encoding = encode_draco_mesh(mesh, options, where);
  const TriangleMesh decoded = canonical_ground_mesh(decode_draco_mesh(encoding.bytes, where), cell_m, where);
  TBV_CHECK(decoded.triangles == mesh.triangles, where,
            "the decoded mesh has other triangles than the input ({} vs {}); is the input canonical?",
            decoded.triangles.size(), mesh.triangles.size());
  encoding.max_error_m = max_vertex_distance(mesh, decoded, where);
  TBV_CHECK(encoding.max_error_m < options.max_error_m, where,
            "decoded vertices are up to {} m off (limit {} m) at {} position bits", encoding.max_error_m,
            options.max_error_m, encoding.position_bits);
  return encoding;
}

TriangleMesh load_ground_mesh(const std::filesystem::path& drc_path, double cell_m) {
  return canonical_ground_mesh(decode_draco_mesh(read_file(drc_path), drc_path.string()), cell_m,
                               drc_path.string());
}

GroundMeshHeights::GroundMeshHeights(const TriangleMesh& mesh, double cell_m) : cell_m_(cell_m) {
  TBV_CHECK(std::isfinite(cell_m) && cell_m > 0, "ground mesh", "cell size must be > 0 m, got {}", cell_m);
  TBV_CHECK(has_valid_indices(mesh), "ground mesh", "a triangle refers to a vertex that does not exist");
  for (const auto& triangle : mesh.triangles) {
    const CellTriangle t = cell_triangle(mesh, triangle, cell_m, "ground mesh");
    Corners& corners = cells_[cell_key(t.i, t.j)];
    for (int k = 0; k < 3; ++k) {
      corners.h[t.corners[k]] = mesh.vertices[triangle[k]].z();
      corners.seen |= static_cast<unsigned char>(1u << t.corners[k]);
    }
  }
  // A cell only counts when both of its triangles gave all four corners.
  std::erase_if(cells_, [](const auto& entry) { return entry.second.seen != 0xF; });
}

double GroundMeshHeights::height_at(double x, double y) const {
  const double u = x / cell_m_, v = y / cell_m_;
  if (!(std::abs(u) < kMaxLatticeIndex && std::abs(v) < kMaxLatticeIndex)) return kNaN;
  const double i = std::floor(u), j = std::floor(v);
  const auto it = cells_.find(cell_key(static_cast<std::int64_t>(i), static_cast<std::int64_t>(j)));
  if (it == cells_.end()) return kNaN;
  const double* h = it->second.h;
  const double fx = u - i, fy = v - j;
  // The diagonal runs from b (1, 0) to c (0, 1): T1 = (a, b, c) below it, T2 = (c, b, d) above.
  if (fx + fy <= 1.0) return h[0] + fx * (h[1] - h[0]) + fy * (h[2] - h[0]);
  return h[3] + (1.0 - fx) * (h[2] - h[3]) + (1.0 - fy) * (h[1] - h[3]);
}

}  // namespace tbv
