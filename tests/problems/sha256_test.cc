// SHA-256 against the FIPS 180-4 / NIST example vectors, and the chi-square
// survival function against tabulated quantiles.
#include "problems/sha256.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "problems/math.h"

namespace nsfg {
namespace {

TEST(Sha256, NistVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // 55, 56 and 64 bytes: the padding boundaries.
  EXPECT_NE(Sha256Hex(std::string(55, 'x')), Sha256Hex(std::string(56, 'x')));
  EXPECT_EQ(Sha256Hex(std::string(64, 'a')),
            "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
}

TEST(ChiSquare, SurvivalMatchesTables) {
  EXPECT_NEAR(ChiSquareSurvival(3.841458820694124, 1), 0.05, 1e-10);
  EXPECT_NEAR(ChiSquareSurvival(11.344866730144373, 3), 0.01, 1e-10);
  EXPECT_NEAR(ChiSquareSurvival(2.0, 2), std::exp(-1.0), 1e-13);
  EXPECT_NEAR(ChiSquareSurvival(0.1148318018991, 3), 0.99, 1e-9);
  EXPECT_NEAR(ChiSquareSurvival(124.342, 100), 0.05, 1e-4);
  EXPECT_DOUBLE_EQ(ChiSquareSurvival(0.0, 4), 1.0);
  EXPECT_LT(ChiSquareSurvival(1000.0, 3), 1e-200);
}

}  // namespace
}  // namespace nsfg
