#pragma once
// An indexed triangle mesh: vertices are shared between triangles, a triangle is three vertex
// indices, counter-clockwise seen from the side its normal points to (for the ground mesh: seen
// from above, so normals point up). Header-only: it is plain data plus two small queries.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace tbv {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  bool empty() const { return triangles.empty(); }
  bool operator==(const TriangleMesh&) const = default;
};

/// The axis-aligned box of all vertices (an empty box when there are none).
inline Eigen::AlignedBox3d bounding_box(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;  // default-constructed = empty
  for (const Eigen::Vector3d& v : mesh.vertices) box.extend(v);
  return box;
}

/// True when every triangle index names an existing vertex.
inline bool has_valid_indices(const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t index : t)
      if (index >= n) return false;
  return true;
}

}  // namespace tbv
