#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sterling/core/novelty.hpp"

using namespace sterling::core;

namespace {
// Bank: 2-d features on the unit circle's first quadrant (angles 0..90 deg every 10 deg).
NoveltyBank quadrantBank(int k = 2, float threshold = 0.0f) {
  NoveltyBank b;
  b.dim = 2;
  for (int a = 0; a <= 90; a += 10) {
    b.bank.push_back(static_cast<float>(std::cos(a * M_PI / 180.0)));
    b.bank.push_back(static_cast<float>(std::sin(a * M_PI / 180.0)));
  }
  b.k = k;
  b.threshold = threshold;
  return b;
}

float bruteKth(const NoveltyBank& b, const float* f) {
  std::vector<float> d;
  for (int j = 0; j < b.size(); ++j) {
    float s = 0.0f;
    for (int i = 0; i < b.dim; ++i) s += (f[i] - b.bank[j * b.dim + i]) * (f[i] - b.bank[j * b.dim + i]);
    d.push_back(std::sqrt(s));
  }
  std::sort(d.begin(), d.end());
  return d[b.k - 1];
}
}  // namespace

TEST(NoveltyBank, KthNeighbourDistancesMatchBruteForceAcrossBlocks) {
  NoveltyBank b = quadrantBank(3);
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> f(2 * 600);  // more than one 256-feature block
  for (float& v : f) v = n(rng);
  const std::vector<float> d = kthNeighbourDistances(b, f.data(), 600);
  ASSERT_EQ(d.size(), 600u);
  for (int i = 0; i < 600; ++i) EXPECT_NEAR(d[i], bruteKth(b, &f[2 * i]), 1e-4f) << i;
  // A bank feature itself: its k-th neighbour (itself first) is one 10-degree step away for k = 2.
  b.k = 2;
  const float on[2] = {b.bank[8], b.bank[9]};
  EXPECT_NEAR(kthNeighbourDistances(b, on, 1)[0], 2.0 * std::sin(5.0 * M_PI / 180.0), 1e-5);
}

TEST(NoveltyBank, CalibrationIsTheHeldOutQuantileAndScoresAreRelativeToIt) {
  NoveltyBank b = quadrantBank(1);
  // Held-out features at distances 0.1, 0.2, ..., 1.0 beyond the bank point (1, 0) along x.
  std::vector<float> held;
  for (int i = 1; i <= 10; ++i) held.insert(held.end(), {1.0f + 0.1f * i, 0.0f});
  EXPECT_NEAR(calibrateNoveltyThreshold(b, held.data(), 10, 1.0), 1.0f, 1e-5f);  // the maximum
  EXPECT_NEAR(calibrateNoveltyThreshold(b, held.data(), 10, 0.5), 0.5f, 1e-5f);  // the 5th of 10
  b.threshold = calibrateNoveltyThreshold(b, held.data(), 10, 0.9);
  EXPECT_NEAR(b.threshold, 0.9f, 1e-5f);
  const NoveltyDetector det(b);
  const float probe[4] = {1.45f, 0.0f, 3.0f, 0.0f};
  const std::vector<float> s = det.scores(probe, 2);
  EXPECT_NEAR(s[0], 0.45f / 0.9f, 1e-4f);
  EXPECT_NEAR(s[1], 2.0f / 0.9f, 1e-4f);
  EXPECT_THROW(calibrateNoveltyThreshold(b, held.data(), 10, 0.0), std::invalid_argument);
  EXPECT_THROW(calibrateNoveltyThreshold(b, held.data(), 0, 0.99), std::invalid_argument);
}

TEST(NoveltyDetector, NovelSeenSquaresTakeTheNovelCostUnseenStayUnseen) {
  const NoveltyDetector det(quadrantBank(1, 0.3f));
  // near the bank, far from it, far but unseen, NaN (novel: a feature that is not finite)
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float f[8] = {0.95f, 0.1f, -1.0f, -1.0f, -1.0f, -1.0f, nan, 0.0f};
  std::vector<float> costs{0.2f, 0.1f, -1.0f, 0.0f};
  const std::vector<uint8_t> novel = det.apply(f, 4, 0.9f, costs);
  EXPECT_EQ(novel, (std::vector<uint8_t>{0, 1, 0, 1}));
  EXPECT_FLOAT_EQ(costs[0], 0.2f);
  EXPECT_FLOAT_EQ(costs[1], 0.9f);
  EXPECT_FLOAT_EQ(costs[2], -1.0f);
  EXPECT_FLOAT_EQ(costs[3], 0.9f);
  EXPECT_TRUE(std::isinf(det.scores(&f[6], 1)[0]));
  std::vector<float> wrong(3, 0.0f);
  EXPECT_THROW(det.apply(f, 4, 0.9f, wrong), std::invalid_argument);
  EXPECT_THROW(det.apply(f, 4, 1.5f, costs), std::invalid_argument);
}

TEST(NoveltyBank, RefusesWhatCannotBeScored) {
  NoveltyBank b = quadrantBank(2, 0.3f);
  EXPECT_NO_THROW(NoveltyDetector{b});
  b.threshold = 0.0f;
  EXPECT_THROW(NoveltyDetector{b}, std::invalid_argument);  // not calibrated
  b = quadrantBank(11, 0.3f);
  EXPECT_THROW(NoveltyDetector{b}, std::invalid_argument);  // 10 features, k = 11
  b = quadrantBank(0, 0.3f);
  EXPECT_THROW(NoveltyDetector{b}, std::invalid_argument);
  b = quadrantBank(2, 0.3f);
  b.bank.pop_back();
  EXPECT_THROW(NoveltyDetector{b}, std::invalid_argument);  // not whole rows
  b = quadrantBank(2, 0.3f);
  b.bank[3] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(NoveltyDetector{b}, std::invalid_argument);
  NoveltyParams p;
  EXPECT_FALSE(p.enabled);  // off unless asked for (README "Unseen terrain")
  p.novel_cost = 1.2;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}
