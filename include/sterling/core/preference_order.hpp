// Operator preferences changed at runtime, without retraining. STERLING's costs come from a ranking
// of feature clusters, so a new ranking needs only the clusters: an exported model carries their
// centres (and, where the training data had terrain labels, each cluster's majority terrain), and a
// new order gives each cluster the cost of its tier. ROS-free: the costmap nodelet and the benchmark
// use it.
#pragma once

#include <string>
#include <vector>

namespace sterling {
namespace core {

/// The clusters of a model's visual features.
struct FeatureClusters {
  int dim = 0;                     ///< feature dimension
  std::vector<float> centers;      ///< size() * dim, row-major
  std::vector<std::string> names;  ///< one per cluster (its majority terrain), or empty when unknown
  int size() const { return dim > 0 ? static_cast<int>(centers.size()) / dim : 0; }
  /// Index of the centre nearest (Euclidean) to `feature` (dim values).
  int nearest(const float* feature) const;
  /// throws std::invalid_argument: dim < 1, centres not a whole number of rows, not finite, names of another count
  void validate() const;
};

/// A ranking of the clusters in tiers, most preferred first: "2>0=3>1" by cluster id, or by terrain
/// name where the clusters are named ("cement_sidewalk=grass>mulch>bush": a name stands for every
/// cluster of that majority terrain). Every cluster is ranked exactly once. A name no cluster has
/// (the operator knows more terrains than the model has clusters of) is listed in ignored(), and a
/// tier left without clusters is dropped, as `rank --order-terrains` does.
class PreferenceOrder {
 public:
  /// @throws std::invalid_argument naming the token: unknown id, a cluster ranked twice or not at
  ///         all, an empty tier, names for clusters that have none, no name matching any cluster.
  static PreferenceOrder parse(const std::string& text, const FeatureClusters& clusters);

  int tiers() const { return tiers_; }
  const std::vector<int>& tierOfCluster() const { return tier_of_; }
  /// Cost per cluster, linear in the tier: tier i of n costs i / (n - 1) (all 0 for one tier), as the
  /// benchmark's tier ablation and the supervised baseline score the ranking.
  std::vector<float> clusterCosts() const;
  /// The order by cluster id ("1=4>0=2>3"), whatever form it was given in.
  std::string canonical() const;
  const std::string& text() const { return text_; }
  /// Terrain names of the order that no cluster of the model has.
  const std::vector<std::string>& ignored() const { return ignored_; }

 private:
  std::string text_;
  std::vector<std::string> ignored_;
  int tiers_ = 0;
  std::vector<int> tier_of_;
};

/// The cost of each of `n` features (n * clusters.dim values): its nearest cluster's cost; NaN for a
/// feature with a non-finite value.
std::vector<float> costsByCluster(const float* features, int n, const FeatureClusters& clusters,
                                  const std::vector<float>& cluster_costs);

}  // namespace core
}  // namespace sterling
