// Terrain the model never saw in training. STERLING's costs come from a ranking of feature clusters,
// so a patch unlike any training patch would otherwise take the cost of whichever cluster happens to
// be nearest (measured: sand, in no training world, lands mostly in a cement sidewalk cluster). The
// score is the distance of a patch's feature to its k-th nearest neighbour in a bank of training
// features (deep nearest-neighbour out-of-distribution detection, Sun et al., ICML 2022), over a
// threshold calibrated as the `quantile` of the same distance on held-out training patches: above 1
// is novel and costs `novel_cost`. ROS-free: the costmap nodelet, the benchmark and `export`
// (calibration) use it.
#pragma once

#include <cstdint>
#include <vector>

namespace sterling {
namespace core {

/// What a costmap does with novel terrain (the costmap nodelet's ~costmap/novelty, ~costmap/novel_cost).
struct NoveltyParams {
  /// Use the model's novelty bank when it carries one. Off by default: with the encoders of Table 1
  /// the score flags known terrain seen from afar about as often as sand (README "Unseen terrain").
  bool enabled = false;
  double novel_cost = 1.0;  ///< cost in [0, 1] of a novel square (1: as bad as the worst tier)
  void validate() const;    ///< throws std::invalid_argument naming the field
};

/// Training features and how a feature's novelty is scored against them.
struct NoveltyBank {
  int dim = 0;                ///< feature dimension
  std::vector<float> bank;    ///< size() * dim training features, row-major
  int k = 5;                  ///< the k-th nearest bank feature's distance is the novelty distance
  float threshold = 0.0f;     ///< distance at which the score is 1 (calibrated; 0 = not yet)
  int size() const { return dim > 0 ? static_cast<int>(bank.size()) / dim : 0; }
  /// throws std::invalid_argument: dim < 1, a bank not of whole rows, fewer than k rows, not finite,
  /// k < 1, or (with `need_threshold`) a threshold that is not positive and finite.
  void validate(bool need_threshold = true) const;
};

/// The k-th nearest neighbour distance (Euclidean) of each of `n` features (n * dim values) in the
/// bank; infinity for a feature that is not finite.
std::vector<float> kthNeighbourDistances(const NoveltyBank& bank, const float* features, int n);

/// The threshold: the `quantile` (nearest rank; 1 = the maximum) of the held-out features'
/// kthNeighbourDistances. @throws std::invalid_argument for no finite held-out feature or a
/// quantile outside (0, 1].
float calibrateNoveltyThreshold(const NoveltyBank& bank, const float* features, int n, double quantile);

class NoveltyDetector {
 public:
  /// @throws std::invalid_argument as NoveltyBank::validate().
  explicit NoveltyDetector(NoveltyBank bank);

  const NoveltyBank& bank() const { return bank_; }
  /// kthNeighbourDistances over the threshold, per feature: above 1 is novel.
  std::vector<float> scores(const float* features, int n) const;
  /// Sets costs[i] = novel_cost where feature i is novel and costs[i] is seen (>= 0: an unseen or
  /// invalid cost stays unseen); returns one flag per feature (1 novel).
  /// @throws std::invalid_argument if costs.size() != n or novel_cost is outside [0, 1].
  std::vector<uint8_t> apply(const float* features, int n, float novel_cost, std::vector<float>& costs) const;

 private:
  NoveltyBank bank_;
};

}  // namespace core
}  // namespace sterling
