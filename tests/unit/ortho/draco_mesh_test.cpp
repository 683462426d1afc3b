#include "formats/draco_mesh.h"

#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <random>

#include "core/error.h"
#include "core/files.h"
#include "test_support.h"

namespace tbv {
namespace {

// A random mesh with city-like coordinates: a jittered grid of `n x n` vertices near
// (5000, 2400) with heights 40..80 m, and two triangles per grid cell in shuffled order.
TriangleMesh random_mesh(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.4, 0.4), height(40.0, 80.0);
  TriangleMesh mesh;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      mesh.vertices.emplace_back(5000.0 + i + jitter(rng), 2400.0 + j + jitter(rng), height(rng));
  const auto at = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      mesh.triangles.push_back({at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)});
    }
  std::shuffle(mesh.triangles.begin(), mesh.triangles.end(), rng);
  return mesh;
}

TEST(DracoMesh, PositionBitsFollowFromExtentAndErrorBound) {
  // 2^b - 1 >= sqrt(3) * extent / error: 50 m at 5 mm -> 17321 -> 15 bits; 40 m -> 13857 -> 14;
  // 1000 m -> 346411 -> 19 bits.
  EXPECT_EQ(draco_position_bits_for(50.0, 0.005), 15);
  EXPECT_EQ(draco_position_bits_for(40.0, 0.005), 14);
  EXPECT_EQ(draco_position_bits_for(1000.0, 0.005), 19);
  EXPECT_EQ(draco_position_bits_for(0.0, 0.005), 1);
  EXPECT_THROW(draco_position_bits_for(1e9, 1e-6), Error);
  EXPECT_THROW(draco_position_bits_for(10.0, 0.0), Error);
}

DracoOptions with_method(DracoMethod method, int bits = 0) {
  DracoOptions options;
  options.method = method;
  options.position_bits = bits;
  return options;
}

// Decoded vertex -> index of the nearest original vertex (brute force), and that distance.
std::vector<std::uint32_t> nearest_originals(const TriangleMesh& original, const TriangleMesh& decoded,
                                             double& worst) {
  std::vector<std::uint32_t> match(decoded.vertices.size());
  worst = 0;
  for (std::size_t k = 0; k < decoded.vertices.size(); ++k) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < original.vertices.size(); ++i) {
      const double d = (original.vertices[i] - decoded.vertices[k]).squaredNorm();
      if (d < best) best = d, match[k] = static_cast<std::uint32_t>(i);
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return match;
}

// Triangles as sorted list of corner triples, each rotated to start at its smallest index
// (so the winding is kept): equal lists = the same faces in any order.
std::vector<std::array<std::uint32_t, 3>> face_set(std::vector<std::array<std::uint32_t, 3>> faces) {
  for (auto& f : faces) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  std::sort(faces.begin(), faces.end());
  return faces;
}

TEST(DracoMesh, SequentialRoundTripKeepsOrderWithinFiveMillimetres) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    const TriangleMesh mesh = random_mesh(40 + static_cast<int>(seed) * 7, seed);
    const DracoEncoding encoding = encode_draco_mesh(mesh, with_method(DracoMethod::sequential), "random");
    const TriangleMesh decoded = decode_draco_mesh(encoding.bytes, "random");
    ASSERT_EQ(decoded.triangles.size(), mesh.triangles.size());
    EXPECT_EQ(decoded.triangles, mesh.triangles);  // same faces, same order, same corners
    EXPECT_LT(max_vertex_distance(mesh, decoded, "random"), 0.005);
    // The auto bits follow from the box (46..61 m -> 14 or 15 bits).
    EXPECT_EQ(encoding.position_bits, draco_position_bits_for(bounding_box(mesh).sizes().maxCoeff(), 0.005));
  }
}

TEST(DracoMesh, EdgebreakerRoundTripKeepsFacesAndWindingInAnotherOrder) {
  for (const std::uint32_t seed : {4u, 5u}) {
    const TriangleMesh mesh = random_mesh(35, seed);
    const DracoEncoding encoding = encode_draco_mesh(mesh, with_method(DracoMethod::edgebreaker), "random");
    const TriangleMesh decoded = decode_draco_mesh(encoding.bytes, "random");
    ASSERT_EQ(decoded.triangles.size(), mesh.triangles.size());
    EXPECT_NE(decoded.triangles, mesh.triangles);  // renumbered: order is not preserved
    double worst = 0;
    const std::vector<std::uint32_t> match = nearest_originals(mesh, decoded, worst);
    EXPECT_LT(worst, 0.005);
    std::vector<std::array<std::uint32_t, 3>> mapped;
    for (const auto& t : decoded.triangles) mapped.push_back({match[t[0]], match[t[1]], match[t[2]]});
    EXPECT_EQ(face_set(mapped), face_set(mesh.triangles));
    // Smaller than the order-keeping sequential file even for these incompressible random heights.
    EXPECT_LT(encoding.bytes.size(),
              encode_draco_mesh(mesh, with_method(DracoMethod::sequential), "r").bytes.size());
  }
}

TEST(DracoMesh, ConfiguredBitsAreUsed) {
  const TriangleMesh mesh = random_mesh(30, 7);
  const DracoEncoding fine = encode_draco_mesh(mesh, with_method(DracoMethod::sequential, 20), "m");
  EXPECT_EQ(fine.position_bits, 20);
  // 30 m box / 2^20 / 2 ~ 0.015 mm, plus float32 rounding of x ~ 5000 m (half an ulp, 0.24 mm).
  EXPECT_LT(max_vertex_distance(mesh, decode_draco_mesh(fine.bytes, "m"), "m"), 0.0004);
  // 8 bits: 30 m / 255 / 2 ~ 6 cm, which a caller's check must refuse.
  const DracoEncoding coarse = encode_draco_mesh(mesh, with_method(DracoMethod::sequential, 8), "m");
  EXPECT_GT(max_vertex_distance(mesh, decode_draco_mesh(coarse.bytes, "m"), "m"), 0.005);
  EXPECT_THROW(encode_draco_mesh(mesh, with_method(DracoMethod::sequential, 31), "m"), Error);
  EXPECT_THROW(encode_draco_mesh(mesh, with_method(DracoMethod::sequential, -1), "m"), Error);
}

TEST(DracoMesh, MethodNames) {
  EXPECT_EQ(parse_draco_method("edgebreaker", "cfg"), DracoMethod::edgebreaker);
  EXPECT_EQ(parse_draco_method("sequential", "cfg"), DracoMethod::sequential);
  EXPECT_EQ(to_string(DracoMethod::sequential), "sequential");
  EXPECT_THROW(parse_draco_method("kd_tree", "cfg"), Error);
  EXPECT_EQ(draco_version(), "1.5.5");  // Debian 12's libdraco7; the sidecar records it
}

TEST(DracoMesh, EncodingIsDeterministicForAnyThreadCount) {
  const TriangleMesh mesh = random_mesh(50, 11);
  for (const DracoMethod method : {DracoMethod::edgebreaker, DracoMethod::sequential}) {
    const std::string first = encode_draco_mesh(mesh, with_method(method), "m").bytes;
    EXPECT_EQ(encode_draco_mesh(mesh, with_method(method), "m").bytes, first);
    // Encode concurrently from several TBB workers: every copy is byte-identical.
    for (const std::size_t threads : {std::size_t{1}, std::size_t{2}, std::size_t{4}}) {
      oneapi::tbb::global_control limit(oneapi::tbb::global_control::max_allowed_parallelism, threads);
      std::vector<std::string> copies(6);
      oneapi::tbb::parallel_for(std::size_t{0}, copies.size(), [&](std::size_t k) {
        copies[k] = encode_draco_mesh(mesh, with_method(method), "m").bytes;
      });
      for (const auto& copy : copies) EXPECT_EQ(copy, first);
    }
  }
}

TEST(DracoMesh, CorruptOrForeignBytesAreErrors) {
  const std::string good = encode_draco_mesh(random_mesh(20, 5), DracoOptions{}, "m").bytes;
  EXPECT_THROW(decode_draco_mesh("", "empty.drc"), Error);
  EXPECT_THROW(decode_draco_mesh("not a draco file at all", "text.drc"), Error);
  EXPECT_THROW(decode_draco_mesh(good.substr(0, good.size() / 2), "cut.drc"), Error);
  try {
    decode_draco_mesh(good.substr(0, 3), "short.drc");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "short.drc");
  }
  // Flipping bytes anywhere must give an error or a well-formed mesh, never a crash.
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bad = good;
    for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] = static_cast<char>(rng());
    try {
      const TriangleMesh mesh = decode_draco_mesh(bad, "flipped.drc");
      EXPECT_TRUE(has_valid_indices(mesh));
    } catch (const Error&) {
    }
  }
}

TEST(DracoMesh, HeaderCountsAreBoundedByTheFileSizeBeforeDecoding) {
  // Both methods decode through the bound (the counts the writer puts in the header pass it).
  for (const DracoMethod method : {DracoMethod::edgebreaker, DracoMethod::sequential}) {
    DracoOptions options;
    options.method = method;
    const TriangleMesh mesh = random_mesh(30, 3);
    const std::string bytes = encode_draco_mesh(mesh, options, "m").bytes;
    // The header is read where the bitstream puts the counts: they are the mesh's own.
    const auto [first, second] = draco_header_counts(bytes, "m.drc");
    if (method == DracoMethod::edgebreaker) {
      EXPECT_EQ(first, mesh.vertices.size());
      EXPECT_EQ(second, mesh.triangles.size());
    } else {
      EXPECT_EQ(first, mesh.triangles.size());
      EXPECT_EQ(second, mesh.vertices.size());
    }
    EXPECT_EQ(decode_draco_mesh(bytes, "m.drc").triangles.size(), mesh.triangles.size()) << to_string(method);
  }
  // The fuzzer's decompression bomb: 101 bytes whose header makes libdraco allocate 3.4 GB.
  const std::string bomb = read_file(testing::source_dir() / "tests" / "fuzz" / "corpus" / "draco_mesh" /
                                     "oom-cf8006dbc9267bae0c92f02c65583b8a377f69af");
  ASSERT_EQ(bomb.size(), 101u);
  try {
    decode_draco_mesh(bomb, "bomb.drc");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "bomb.drc");
  }
  // The same shape in a 2.2 edgebreaker header: 2^31 faces declared in a 40-byte file.
  std::string forged = encode_draco_mesh(random_mesh(4, 1), DracoOptions{}, "m").bytes.substr(0, 12);
  forged += std::string("\x10\x80\x80\x80\x80\x08", 6) + std::string(22, '\0');
  try {
    decode_draco_mesh(forged, "forged.drc");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("declares 2147483648 vertices/faces in a 40-byte file"),
              std::string::npos)
        << e.what();
  }
}

TEST(DracoMesh, UnencodableMeshesAreErrors) {
  TriangleMesh empty;
  EXPECT_THROW(encode_draco_mesh(empty, DracoOptions{}, "m"), Error);
  TriangleMesh bad_index = random_mesh(5, 1);
  bad_index.triangles[0][1] = 999;
  EXPECT_THROW(encode_draco_mesh(bad_index, DracoOptions{}, "m"), Error);
  TriangleMesh nan_vertex = random_mesh(5, 1);
  nan_vertex.vertices[3].z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(encode_draco_mesh(nan_vertex, DracoOptions{}, "m"), Error);
}

}  // namespace
}  // namespace tbv
