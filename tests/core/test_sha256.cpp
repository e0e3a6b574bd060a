// SHA-256 (suite `Sha256`) against the test vectors of FIPS 180-4 (NIST's
// "SHA256.pdf" examples and the million-'a' message).
#include <string>

#include <gtest/gtest.h>

#include "sootfit/core/sha256.hpp"

namespace {

TEST(Sha256, MatchesTheStandardTestVectors) {
  EXPECT_EQ(sootfit::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sootfit::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // 448 bits: the padding spills into a second block.
  EXPECT_EQ(sootfit::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sootfit::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, AddingInPiecesGivesTheDigestOfTheWhole) {
  const std::string text = "the quick brown fox jumps over the lazy dog, sixty-four bytes and more";
  sootfit::Sha256 pieces;
  for (std::size_t i = 0; i < text.size(); i += 7) pieces.add(std::string_view(text).substr(i, 7));
  EXPECT_EQ(pieces.hex(), sootfit::sha256_hex(text));
}

}  // namespace
