#include "formats/draco_mesh.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/draco_version.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>

#include "core/error.h"

namespace tbv {

namespace {

constexpr int kMaxPositionBits = 30;  // Draco rejects more

void check_encodable(const TriangleMesh& mesh, const std::string& where) {
  TBV_CHECK(!mesh.triangles.empty(), where, "cannot encode an empty mesh (no triangles)");
  TBV_CHECK(mesh.vertices.size() < std::numeric_limits<std::uint32_t>::max(), where,
            "{} vertices is too many", mesh.vertices.size());
  TBV_CHECK(has_valid_indices(mesh), where, "a triangle refers to a vertex that does not exist");
  for (const Eigen::Vector3d& v : mesh.vertices) {
    // Converting a double beyond the float range to float is undefined behaviour.
    const bool representable = v.allFinite() && v.cwiseAbs().maxCoeff() < static_cast<double>(FLT_MAX);
    TBV_CHECK(representable, where, "vertex ({}, {}, {}) cannot be stored as float32", v.x(), v.y(), v.z());
  }
}

/// A Draco mesh whose point i is vertex i and whose face f is triangle f.
std::unique_ptr<draco::Mesh> to_draco(const TriangleMesh& mesh) {
  auto out = std::make_unique<draco::Mesh>();
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  out->set_num_points(n);
  draco::GeometryAttribute position;
  position.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 3 * sizeof(float),
                0);
  const int id = out->AddAttribute(position, /*identity_mapping=*/true, n);
  draco::PointAttribute* attribute = out->attribute(id);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Eigen::Vector3f v = mesh.vertices[i].cast<float>();
    const float xyz[3] = {v.x(), v.y(), v.z()};
    attribute->SetAttributeValue(draco::AttributeValueIndex(i), xyz);
  }
  out->SetNumFaces(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    out->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
                 {draco::PointIndex(t[0]), draco::PointIndex(t[1]), draco::PointIndex(t[2])});
  }
  return out;
}

/// Little-endian base-128 varint at bytes[at], advancing `at`; nullopt when truncated or longer
/// than 32 bits.
std::optional<std::uint64_t> read_varint(std::string_view bytes, std::size_t& at) {
  std::uint64_t value = 0;
  for (int shift = 0; shift < 35 && at < bytes.size(); shift += 7) {
    const auto byte = static_cast<std::uint8_t>(bytes[at++]);
    value |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  return std::nullopt;
}

/// libdraco allocates its corner table from the face and vertex counts of the connectivity
/// header before it reads a single symbol, so a few damaged bytes can ask for gigabytes. The
/// counts are read here first (Draco bitstream 2.2, which libdraco 1.5 writes: "DRACO", major,
/// minor, geometry type, method, 16-bit flags; edgebreaker: traversal type, varint vertices,
/// varint faces; sequential: varint faces, varint points) and bounded by the input's size: a
/// valid edgebreaker mesh spends a fraction of a bit per face, tbvgen's about 8 bits per face,
/// so more than kMaxCountPerByte per input byte is not a mesh that file can hold.
constexpr std::uint64_t kMaxCountPerByte = 64;
constexpr std::uint64_t kMaxCountSlack = 1024;

std::pair<std::uint64_t, std::uint64_t> header_counts(std::string_view bytes, const std::string& where) {
  constexpr std::size_t kHeaderBytes = 11;
  TBV_CHECK(bytes.size() >= kHeaderBytes && bytes.substr(0, 5) == "DRACO", where, "not a Draco file");
  const int major = static_cast<std::uint8_t>(bytes[5]), minor = static_cast<std::uint8_t>(bytes[6]);
  TBV_CHECK(major == 2 && minor == 2, where,
            "Draco bitstream version {}.{}; tbvgen reads 2.2, the version its writer (libdraco 1.5) makes",
            major, minor);
  const auto method = static_cast<std::uint8_t>(bytes[8]);
  const auto flags = static_cast<std::uint16_t>(static_cast<std::uint8_t>(bytes[9]) |
                                                static_cast<std::uint8_t>(bytes[10]) << 8);
  TBV_CHECK((flags & 0x8000) == 0, where, "Draco file carries metadata, which tbvgen's writer never adds");
  TBV_CHECK(method <= 1, where, "unknown Draco encoding method {}", method);
  std::size_t at = kHeaderBytes + (method == 1 ? 1 : 0);  // edgebreaker: traversal type first
  const std::optional<std::uint64_t> first = read_varint(bytes, at), second = read_varint(bytes, at);
  TBV_CHECK(first && second, where, "truncated Draco connectivity header");
  return {*first, *second};
}

void check_header_counts(std::string_view bytes, const std::string& where) {
  const auto [first, second] = header_counts(bytes, where);
  const std::uint64_t limit = kMaxCountPerByte * bytes.size() + kMaxCountSlack;
  TBV_CHECK(first <= limit && second <= limit, where,
            "Draco connectivity header declares {} vertices/faces in a {}-byte file (at most {}): corrupt",
            std::max(first, second), bytes.size(), limit);
}

std::unique_ptr<draco::Mesh> decode_to_draco(std::string_view bytes, const std::string& where) {
  check_header_counts(bytes, where);
  draco::DecoderBuffer type_buffer;
  type_buffer.Init(bytes.data(), bytes.size());
  const auto type = draco::Decoder::GetEncodedGeometryType(&type_buffer);
  if (!type.ok()) fail(where, "not a Draco file: {}", type.status().error_msg_string());
  TBV_CHECK(type.value() == draco::TRIANGULAR_MESH, where,
            "Draco file holds a point cloud, not a triangle mesh");

  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) fail(where, "corrupt Draco mesh: {}", decoded.status().error_msg_string());
  std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  TBV_CHECK(mesh != nullptr, where, "corrupt Draco mesh: the decoder returned no mesh");
  return mesh;
}

const draco::PointAttribute& position_attribute(const draco::Mesh& mesh, const std::string& where) {
  const draco::PointAttribute* position = mesh.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  TBV_CHECK(position != nullptr, where, "Draco mesh has no POSITION attribute");
  TBV_CHECK(position->num_components() == 3 && position->data_type() == draco::DT_FLOAT32, where,
            "POSITION must be 3 x float32, got {} component(s) of Draco type {}", position->num_components(),
            static_cast<int>(position->data_type()));
  TBV_CHECK(position->is_mapping_identity() || position->indices_map_size() >= mesh.num_points(), where,
            "POSITION maps {} of {} points", position->indices_map_size(), mesh.num_points());
  return *position;
}

std::vector<Eigen::Vector3d> read_vertices(const draco::Mesh& mesh, const std::string& where) {
  const draco::PointAttribute& position = position_attribute(mesh, where);
  std::vector<Eigen::Vector3d> vertices(mesh.num_points());
  for (std::uint32_t i = 0; i < mesh.num_points(); ++i) {
    const draco::AttributeValueIndex value = position.mapped_index(draco::PointIndex(i));
    TBV_CHECK(value.value() < position.size(), where, "point {} maps to missing position {}", i,
              value.value());
    float xyz[3];
    TBV_CHECK(position.ConvertValue<float>(value, 3, xyz), where, "cannot read position {}", i);
    vertices[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    TBV_CHECK(vertices[i].allFinite(), where, "vertex {} is not finite", i);
  }
  return vertices;
}

std::vector<std::array<std::uint32_t, 3>> read_triangles(const draco::Mesh& mesh, const std::string& where) {
  std::vector<std::array<std::uint32_t, 3>> triangles(mesh.num_faces());
  for (std::uint32_t f = 0; f < mesh.num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh.face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      TBV_CHECK(face[k].value() < mesh.num_points(), where, "face {} refers to point {} of {}", f,
                face[k].value(), mesh.num_points());
      triangles[f][k] = face[k].value();
    }
  }
  return triangles;
}

}  // namespace

std::pair<std::uint64_t, std::uint64_t> draco_header_counts(std::string_view bytes,
                                                            const std::string& where) {
  return header_counts(bytes, where);
}

DracoMethod parse_draco_method(const std::string& name, const std::string& where) {
  if (name == "edgebreaker") return DracoMethod::edgebreaker;
  if (name == "sequential") return DracoMethod::sequential;
  fail(where, "unknown Draco method '{}' (edgebreaker or sequential)", name);
}

std::string to_string(DracoMethod method) {
  return method == DracoMethod::edgebreaker ? "edgebreaker" : "sequential";
}

int draco_position_bits_for(double extent_m, double max_error_m) {
  TBV_CHECK(std::isfinite(extent_m) && extent_m >= 0, "draco", "bad mesh extent {}", extent_m);
  TBV_CHECK(std::isfinite(max_error_m) && max_error_m > 0, "draco", "bad error bound {}", max_error_m);
  // Each axis is off by at most half a step, extent / (2^bits - 1) / 2, so a vertex by at most
  // sqrt(3) times that; keep it within max_error / 2.
  for (int bits = 1; bits <= kMaxPositionBits; ++bits) {
    const double steps = std::ldexp(1.0, bits) - 1.0;
    if (std::sqrt(3.0) * extent_m / steps <= max_error_m) return bits;
  }
  fail("draco", "an extent of {} m needs more than {} bits for an error of {} m", extent_m, kMaxPositionBits,
       max_error_m);
}

int resolve_position_bits(const TriangleMesh& mesh, const DracoOptions& options) {
  if (options.position_bits != 0) return options.position_bits;
  const Eigen::AlignedBox3d box = bounding_box(mesh);
  return draco_position_bits_for(box.isEmpty() ? 0.0 : box.sizes().maxCoeff(), options.max_error_m);
}

DracoEncoding encode_draco_mesh(const TriangleMesh& mesh, const DracoOptions& options,
                                const std::string& where) {
  check_encodable(mesh, where);
  DracoEncoding encoding;
  encoding.position_bits = resolve_position_bits(mesh, options);
  TBV_CHECK(encoding.position_bits >= 1 && encoding.position_bits <= kMaxPositionBits, where,
            "position bits {} not in 1..{}", encoding.position_bits, kMaxPositionBits);
  TBV_CHECK(options.encoding_speed >= 0 && options.encoding_speed <= 10 && options.decoding_speed >= 0 &&
                options.decoding_speed <= 10,
            where, "Draco speeds must be 0..10, got {} / {}", options.encoding_speed, options.decoding_speed);
  const std::unique_ptr<draco::Mesh> draco_mesh = to_draco(mesh);
  draco::Encoder encoder;
  // Never "compress_connectivity" with the sequential method: see the header.
  encoder.SetEncodingMethod(options.method == DracoMethod::edgebreaker ? draco::MESH_EDGEBREAKER_ENCODING
                                                                       : draco::MESH_SEQUENTIAL_ENCODING);
  encoder.SetSpeedOptions(options.encoding_speed, options.decoding_speed);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, encoding.position_bits);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeMeshToBuffer(*draco_mesh, &buffer);
  if (!status.ok()) fail(where, "Draco encoding failed: {}", status.error_msg_string());
  encoding.bytes.assign(buffer.data(), buffer.size());
  return encoding;
}

TriangleMesh decode_draco_mesh(std::string_view bytes, const std::string& where) {
  const std::unique_ptr<draco::Mesh> draco_mesh = decode_to_draco(bytes, where);
  TriangleMesh mesh;
  mesh.vertices = read_vertices(*draco_mesh, where);
  mesh.triangles = read_triangles(*draco_mesh, where);
  return mesh;
}

double max_vertex_distance(const TriangleMesh& a, const TriangleMesh& b, const std::string& where) {
  TBV_CHECK(a.vertices.size() == b.vertices.size(), where, "vertex counts differ: {} vs {}",
            a.vertices.size(), b.vertices.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    worst = std::max(worst, (a.vertices[i] - b.vertices[i]).norm());
  return worst;
}

std::string draco_version() {
  return draco::kDracoVersion;
}

}  // namespace tbv
