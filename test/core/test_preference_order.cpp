#include <gtest/gtest.h>

#include <cmath>

#include "sterling/core/preference_order.hpp"

using namespace sterling::core;

namespace {
// Four clusters on the axes of a 2-d feature space; two are grass.
FeatureClusters fourClusters(bool named = true) {
  FeatureClusters c;
  c.dim = 2;
  c.centers = {1, 0, 0, 1, -1, 0, 0, -1};
  if (named) c.names = {"sidewalk", "grass", "bush", "grass"};
  return c;
}

void expectRefused(const std::string& order, const FeatureClusters& c, const std::string& what) {
  try {
    PreferenceOrder::parse(order, c);
    ADD_FAILURE() << "'" << order << "' accepted, expected a refusal about " << what;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(PreferenceOrder, ClusterIdsGiveTiersAndLinearCosts) {
  const PreferenceOrder p = PreferenceOrder::parse(" 2 > 0=3 >1 ", fourClusters());
  EXPECT_EQ(p.tiers(), 3);
  EXPECT_EQ(p.tierOfCluster(), (std::vector<int>{1, 2, 0, 1}));
  EXPECT_EQ(p.clusterCosts(), (std::vector<float>{0.5f, 1.0f, 0.0f, 0.5f}));
  EXPECT_EQ(p.canonical(), "2>0=3>1");
  EXPECT_EQ(PreferenceOrder::parse("0=1=2=3", fourClusters()).clusterCosts(), (std::vector<float>(4, 0.0f)));
}

TEST(PreferenceOrder, TerrainNamesStandForAllTheirClusters) {
  const PreferenceOrder a = PreferenceOrder::parse("sidewalk>grass>bush", fourClusters());
  EXPECT_EQ(a.canonical(), "0>1=3>2");
  // The operator changes their mind: grass is now as good as the sidewalk. Ids and names mix.
  const PreferenceOrder b = PreferenceOrder::parse("sidewalk=grass>2", fourClusters());
  EXPECT_EQ(b.clusterCosts(), (std::vector<float>{0.0f, 0.0f, 1.0f, 0.0f}));
}

TEST(PreferenceOrder, TerrainsWithoutClustersAreNotedAndTheirTiersDropped) {
  const PreferenceOrder p = PreferenceOrder::parse("sidewalk=red_bricks>mud>grass>bush", fourClusters());
  EXPECT_EQ(p.ignored(), (std::vector<std::string>{"red_bricks", "mud"}));
  EXPECT_EQ(p.tiers(), 3);  // the 'mud' tier had no cluster
  EXPECT_EQ(p.canonical(), "0>1=3>2");
  EXPECT_EQ(p.clusterCosts(), (std::vector<float>{0.0f, 0.5f, 1.0f, 0.5f}));
}

TEST(PreferenceOrder, RefusesOrdersThatDoNotRankEveryClusterOnce) {
  expectRefused("", fourClusters(), "empty");
  expectRefused("0>>1=2=3", fourClusters(), "tier 2 is empty");
  expectRefused("0>1>2", fourClusters(), "does not rank cluster(s) 3 (grass)");
  expectRefused("0>1=3>2>3", fourClusters(), "cluster 3 (grass) is ranked twice");
  expectRefused("grass>1>0=2", fourClusters(), "ranked twice");
  expectRefused("0>1>2>7", fourClusters(), "cluster 7 does not exist");
  expectRefused("mud>sand", fourClusters(), "names no cluster of this model (its clusters' terrains: sidewalk grass bush)");
  expectRefused("sidewalk>mud>bush", fourClusters(), "does not rank cluster(s) 1 (grass), 3 (grass)");
  expectRefused("sidewalk>grass>bush", fourClusters(false), "no terrain names");
}

TEST(PreferenceOrder, FeaturesTakeTheCostOfTheirNearestCluster) {
  const FeatureClusters c = fourClusters();
  const std::vector<float> f{0.9f, 0.1f, -0.2f, -0.8f, -1.0f, 0.05f, 0.0f, 0.7f};
  EXPECT_EQ(c.nearest(&f[0]), 0);
  EXPECT_EQ(c.nearest(&f[2]), 3);
  const std::vector<float> cost = costsByCluster(f.data(), 4, c, PreferenceOrder::parse("sidewalk>grass>bush", c).clusterCosts());
  EXPECT_EQ(cost, (std::vector<float>{0.0f, 0.5f, 1.0f, 0.5f}));
  EXPECT_THROW(costsByCluster(f.data(), 4, c, {0.0f, 1.0f}), std::invalid_argument);
  EXPECT_TRUE(costsByCluster(f.data(), 0, c, std::vector<float>(4, 0.0f)).empty());
  // A non-finite feature has no nearest cluster: no cost (NaN, an unseen cell downstream), not cluster 0's.
  const std::vector<float> bad{NAN, 0.1f, 0.9f, INFINITY};
  const std::vector<float> none = costsByCluster(bad.data(), 2, c, {0.0f, 0.5f, 1.0f, 0.5f});
  EXPECT_TRUE(std::isnan(none[0]) && std::isnan(none[1]));
}

TEST(PreferenceOrder, ClustersAreValidated) {
  FeatureClusters c = fourClusters();
  c.centers.pop_back();
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = fourClusters();
  c.centers[3] = NAN;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = fourClusters();
  c.names.pop_back();
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c.dim = 0;
  EXPECT_THROW(PreferenceOrder::parse("0", c), std::invalid_argument);
}
