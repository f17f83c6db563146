#include <gtest/gtest.h>

#include <set>

#include "ariadne/planner/sdk.h"

using ariadne::planner::SdkSequence;

TEST(Sdk, MatricesAreThePapers) {
  EXPECT_EQ(SdkSequence(2).matrix(), (std::vector<std::uint8_t>{1, 0, 1, 1}));
  EXPECT_EQ(SdkSequence(3).matrix(), (std::vector<std::uint8_t>{1, 0, 0, 0, 1, 0, 1, 1, 1}));
  // Composite d: Kronecker product T_2 ⊗ T_2.
  const SdkSequence s4(4);
  const auto& t4 = s4.matrix();
  const std::vector<std::uint8_t> t2{1, 0, 1, 1};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(t4[i * 4 + j], t2[(i / 2) * 2 + j / 2] & t2[(i % 2) * 2 + j % 2]);
}

TEST(Sdk, MatricesForFiveAndSixDimensionsAreKauthamsAndSquare) {
  const std::vector<std::uint8_t> t2{1, 0, 1, 1}, t3{1, 0, 0, 0, 1, 0, 1, 1, 1};
  // T_6 = T_2 ⊗ T_3.
  const SdkSequence s6(6), s5(5);
  const auto& t6 = s6.matrix();
  ASSERT_EQ(t6.size(), 36u);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_EQ(t6[i * 6 + j], t2[(i / 3) * 2 + j / 3] & t3[(i % 3) * 3 + j % 3]) << i << "," << j;
  // T_5 = the top-left 5×5 of T_6.
  const auto& t5 = s5.matrix();
  ASSERT_EQ(t5.size(), 25u);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) EXPECT_EQ(t5[i * 5 + j], t6[i * 6 + j]) << i << "," << j;
  for (int d = 1; d <= 6; ++d) EXPECT_EQ(SdkSequence(d).matrix().size(), std::size_t(d * d)) << "d=" << d;
}

TEST(Sdk, FirstEightSamplesIn2DAtLevel2) {
  SdkSequence s(2);
  const double expected[8][2] = {{.125, .125}, {.625, .625}, {.125, .625}, {.625, .125},
                                 {.375, .375}, {.875, .875}, {.375, .875}, {.875, .375}};
  for (int k = 0; k < 8; ++k) {
    auto p = s.point(static_cast<std::uint64_t>(k), 2);
    EXPECT_DOUBLE_EQ(p[0], expected[k][0]) << "sample " << k;
    EXPECT_DOUBLE_EQ(p[1], expected[k][1]) << "sample " << k;
  }
}

// Every prefix of 2^(d·k) samples puts exactly one sample in each level-k cell.
void checkPrefix(int d, int maxLevel) {
  SdkSequence s(d);
  for (int level = 1; level <= maxLevel; ++level) {
    const std::uint64_t n = std::uint64_t{1} << (d * level);
    std::set<std::vector<std::uint32_t>> cells;
    for (std::uint64_t k = 0; k < n; ++k) {
      auto idx = s.cellIndex(k, level);
      cells.insert(std::vector<std::uint32_t>(idx.begin(), idx.begin() + d));
    }
    EXPECT_EQ(cells.size(), n) << "d=" << d << " level=" << level;
    // Also at the finer level: the same prefix fills each level-k cell once, wherever it lies inside.
    std::set<std::vector<std::uint32_t>> coarse;
    for (std::uint64_t k = 0; k < n; ++k) {
      auto idx = s.cellIndex(k, level + 2);
      std::vector<std::uint32_t> c(d);
      for (int a = 0; a < d; ++a) c[a] = idx[a] >> 2;
      coarse.insert(c);
    }
    EXPECT_EQ(coarse.size(), n) << "d=" << d << " level=" << level << " at finer resolution";
  }
}

TEST(Sdk, PrefixPropertyIn1D) { checkPrefix(1, 10); }
TEST(Sdk, PrefixPropertyIn2D) { checkPrefix(2, 6); }
TEST(Sdk, PrefixPropertyIn3D) { checkPrefix(3, 4); }
TEST(Sdk, PrefixPropertyIn4D) { checkPrefix(4, 3); }
TEST(Sdk, PrefixPropertyIn5D) { checkPrefix(5, 2); }
TEST(Sdk, PrefixPropertyIn6D) { checkPrefix(6, 2); }

TEST(Sdk, FirstSampleInvertsCellIndex) {
  for (int d = 1; d <= 6; ++d) {
    SdkSequence s(d);
    const int level = d <= 3 ? 4 : 2;
    for (std::uint64_t k = 0; k < (std::uint64_t{1} << (d * level)); k += 7) {
      const auto idx = s.cellIndex(k, level);
      EXPECT_EQ(s.firstSample(idx, level), k) << "d=" << d << " k=" << k;
    }
  }
}

TEST(Sdk, SixtyFourBitIndicesDoNotOverflow) {
  // d = 3 at level 21 uses 63 bits of k.
  SdkSequence s(3);
  const std::uint64_t k = (std::uint64_t{1} << 63) - 1;  // every digit 7
  const auto idx = s.cellIndex(k, 21);
  // T_3 · (1,1,1) = (1,1,1) mod 2: every transformed digit is 7, so each axis index is all ones.
  for (int a = 0; a < 3; ++a) EXPECT_EQ(idx[a], (1u << 21) - 1);
  EXPECT_EQ(s.firstSample(idx, 21), k);
  const auto p = s.point(k, 21);
  for (int a = 0; a < 3; ++a) EXPECT_LT(p[a], 1.0);
}

TEST(Sdk, ChildOfDigitMatchesCellIndex) {
  SdkSequence s(2);
  // The cell at level 1 of sample k is the child that its first digit maps to.
  for (std::uint64_t k = 0; k < 16; ++k) {
    const auto idx = s.cellIndex(k, 1);
    const unsigned child = idx[0] | (idx[1] << 1);
    EXPECT_EQ(s.childOfDigit(static_cast<unsigned>(k & 3)), child);
  }
}

TEST(Sdk, RejectsUnsupportedDimension) {
  EXPECT_THROW(SdkSequence(0), std::invalid_argument);
  EXPECT_THROW(SdkSequence(7), std::invalid_argument);
}
