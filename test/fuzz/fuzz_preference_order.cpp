// PreferenceOrder::parse and costsByCluster on an operator's string (the costmap nodelet's
// ~set_preference_order and ~costmap/preference_order take it from anyone on the ROS graph), over
// 1-8 clusters with or without terrain names. Contract: a refusal is std::invalid_argument; an
// accepted order ranks every cluster once, its canonical form parses back to the same tiers, and
// every cost is in [0, 1].
#include <stdexcept>
#include <string>

#include "fuzz_common.hpp"
#include "sterling/core/preference_order.hpp"

using namespace sterling;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  const std::uint8_t how = in.u8();
  core::FeatureClusters clusters;
  clusters.dim = 1 + (how & 0x03);
  const int k = 1 + ((how >> 2) & 0x07);
  static const char* kNames[] = {"sidewalk", "grass", "bush", "dirt", "grass", "rocks", "sidewalk", "mud"};
  for (int c = 0; c < k; ++c) {
    for (int i = 0; i < clusters.dim; ++i) clusters.centers.push_back(static_cast<float>(in.real(-1.0, 1.0)));
    if (how & 0x20) clusters.names.push_back(kNames[c]);
  }
  std::string text;
  while (!in.empty() && text.size() < 512) text += static_cast<char>(in.u8());
  core::PreferenceOrder order;
  try {
    order = core::PreferenceOrder::parse(text, clusters);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  FUZZ_CHECK(order.tiers() >= 1 && order.tiers() <= k, "%d tiers for %d clusters", order.tiers(), k);
  FUZZ_CHECK(static_cast<int>(order.tierOfCluster().size()) == k, "%zu tiers of clusters", order.tierOfCluster().size());
  for (int t : order.tierOfCluster()) FUZZ_CHECK(t >= 0 && t < order.tiers(), "tier %d of %d", t, order.tiers());
  const core::PreferenceOrder again = core::PreferenceOrder::parse(order.canonical(), clusters);
  FUZZ_CHECK(again.tierOfCluster() == order.tierOfCluster(), "canonical '%s' parses to other tiers", order.canonical().c_str());
  const std::vector<float> costs = order.clusterCosts();
  for (float c : costs) FUZZ_CHECK(c >= 0.0f && c <= 1.0f, "cluster cost %g", c);
  std::vector<float> features(static_cast<std::size_t>(3 * clusters.dim));
  for (std::size_t i = 0; i < features.size(); ++i) features[i] = static_cast<float>(i % 3) - 1.0f;
  for (float c : core::costsByCluster(features.data(), 3, clusters, costs))
    FUZZ_CHECK(c >= 0.0f && c <= 1.0f, "square cost %g", c);
  return 0;
}
