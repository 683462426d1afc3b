#pragma once
// Draco (.drc) encoding and decoding of an indexed triangle mesh (Draco 1.5.5).
//
// Positions are float32 in the file, quantised by Draco to `position_bits` over the mesh's
// bounding box: a step of (largest box side) / (2^bits - 1), so the dequantisation error is at
// most half a step, plus float32 rounding of the coordinates themselves.
//
// Order: the EDGEBREAKER method (default) renumbers vertices and faces, rotates the corners of a
// face (winding kept) and duplicates non-manifold vertices (two cells touching at one corner
// only); on real ground meshes it is ~8x smaller than SEQUENTIAL. SEQUENTIAL keeps vertex and
// face order, but in Draco 1.5.5 only with raw (uncompressed) connectivity: with
// "compress_connectivity" it wrote a 1 m grid mesh that its own decoder rejects (measured; cf.
// google/draco#1013, "Mesh cannot be decoded after sequential encoding", fixed in 1.5.7), so we
// never enable that option.
// Consumers that need an order must restore it (ortho/ground_mesh.h: canonical_ground_mesh).
//
// Decoding untrusted bytes never crashes: every failure is a tbv::Error(where, problem).
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "geometry/triangle_mesh.h"

namespace tbv {

enum class DracoMethod { edgebreaker, sequential };
/// "edgebreaker" / "sequential"; tbv::Error(where, ...) for anything else.
DracoMethod parse_draco_method(const std::string& name, const std::string& where);
std::string to_string(DracoMethod method);

struct DracoOptions {
  /// Position quantisation bits, 1..30; 0 = the fewest bits for which the quantisation error is
  /// at most max_error_m / 2 (see draco_position_bits_for).
  int position_bits = 0;
  /// Upper bound on the decoded vertex error (checked by callers that decode what they wrote).
  double max_error_m = 0.005;
  /// Draco speed options, 0 (best compression) .. 10 (fastest).
  int encoding_speed = 0;
  int decoding_speed = 0;
  DracoMethod method = DracoMethod::edgebreaker;
};

/// The fewest quantisation bits (1..30) for which the worst dequantisation error of a vertex,
/// sqrt(3) half steps of extent_m / (2^bits - 1) (extent_m = the largest side of the bounding
/// box), is at most `max_error_m / 2`; the other half of the budget is left for float32
/// rounding. tbv::Error when 30 bits are not enough.
int draco_position_bits_for(double extent_m, double max_error_m);

/// options.position_bits, or (when 0) draco_position_bits_for the mesh's largest box side.
int resolve_position_bits(const TriangleMesh& mesh, const DracoOptions& options);

/// An encoded mesh together with what the encoder chose (and, once checked by decoding, the
/// measured error).
struct DracoEncoding {
  std::string bytes;
  int position_bits = 0;   // resolved bits
  double max_error_m = 0;  // measured by the caller's round-trip check; 0 until then
};

/// Encodes the mesh (positions only). tbv::Error(where, ...) for an empty mesh, a bad index, a
/// non-finite or out-of-float-range vertex, bad options, or a Draco failure. The same mesh and
/// options give the same bytes.
DracoEncoding encode_draco_mesh(const TriangleMesh& mesh, const DracoOptions& options,
                                const std::string& where);

/// Decodes a .drc mesh with a 3 x float32 POSITION attribute. tbv::Error(where, ...) on anything
/// malformed (not Draco, a point cloud, no positions, non-finite values, bad indices).
TriangleMesh decode_draco_mesh(std::string_view bytes, const std::string& where);

/// The two counts at the start of a Draco 2.2 mesh's connectivity header, which libdraco sizes
/// its tables from before reading any symbol: edgebreaker (vertices, faces), sequential (faces,
/// points). decode_draco_mesh rejects a file whose counts exceed 64 per byte of the file + 1024
/// (a decompression bomb: 101 bytes asked libdraco for 3.4 GB). tbv::Error(where, ...) for
/// another bitstream version, metadata, an unknown method or a truncated header.
std::pair<std::uint64_t, std::uint64_t> draco_header_counts(std::string_view bytes, const std::string& where);

/// The largest Euclidean distance between vertex i of `a` and vertex i of `b`; tbv::Error when
/// the vertex counts differ.
double max_vertex_distance(const TriangleMesh& a, const TriangleMesh& b, const std::string& where);

/// Draco's library version ("1.5.5"), for provenance in sidecar files.
std::string draco_version();

}  // namespace tbv
