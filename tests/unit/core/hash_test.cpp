#include "core/hash.h"

#include <gtest/gtest.h>

#include <string>

namespace tbv {
namespace {

// FIPS 180-4 / NIST example vectors.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalEqualsOneShot) {
  std::string text;
  for (int i = 0; i < 1000; ++i) text += std::to_string(i * 7919);
  for (std::size_t piece : {1u, 3u, 63u, 64u, 65u, 1000u}) {
    Sha256 sha;
    for (std::size_t i = 0; i < text.size(); i += piece) sha.update(std::string_view(text).substr(i, piece));
    EXPECT_EQ(sha.hex_digest(), sha256_hex(text)) << "piece " << piece;
  }
}

TEST(StableHash, FixedValuesAndSpread) {
  // These values are part of the seed contract: changing them changes every negative.
  EXPECT_EQ(stable_hash64("tbv"), stable_hash64("tbv"));
  EXPECT_NE(stable_hash64("a"), stable_hash64("b"));
  EXPECT_NE(hash_combine(1, 2), hash_combine(2, 1));
  EXPECT_EQ(stable_hash64(""), 0xf52a15e9a9b5e89bULL);
  EXPECT_EQ(stable_hash64("tbv"), 0xf1939f6a6dc7da29ULL);
}

}  // namespace
}  // namespace tbv
