// The costmap nodelet's per-frame step, ROS-free: a BEV image and its validity mask -> a
// TerrainCostmap, tiled (one batched forward over the model's patches) or dense (the model's fully
// convolutional `dense` over the whole BEV). The nodelet, bench/runtime_bench and (through the pybind11
// module sterling._model) the closed-loop benchmark and the hike drive this class,
// so the benchmark measures the robot's code.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <string>

#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/novelty.hpp"
#include "sterling/core/preference_order.hpp"
#include "sterling/model/torch_cost_model.hpp"

namespace sterling {
namespace model {

struct CostmapFrame {
  core::TerrainCostmap map;
  int evaluated = 0;  ///< costs the model returned (patches tiled, or squares of the dense output)
  int invalid = 0;    ///< of those, not finite or outside [0, 1]: published as unseen
  int novel = 0;      ///< cells of the map costed as novel terrain
};

class Costmapper {
 public:
  /// `requested.patch_px` is replaced by the model's; a stride that does not divide the model's patch,
  /// or a dense stride the model cannot give, falls back to tiling (strideRefusal() says why). Novel terrain is scored when `novelty.enabled` and the
  /// model carries a novelty bank (noveltyRefusal() says why not otherwise).
  /// @throws std::invalid_argument for a BEV that does not split into the model's patches or a novel
  /// cost outside [0, 1].
  Costmapper(const TorchCostModel& model, const core::BevSpec& bev, core::TilerParams requested,
             core::NoveltyParams novelty = {});

  const core::CostmapTiler& tiler() const { return tiler_; }
  const core::BevSpec& bev() const { return bev_; }
  /// Why the requested stride is not used ("" when it is).
  const std::string& strideRefusal() const { return why_; }
  /// Whether novel terrain is scored, and why not when it was asked for ("" when it is or was not asked).
  bool scoresNovelty() const { return static_cast<bool>(novelty_); }
  const std::string& noveltyRefusal() const { return novelty_why_; }

  /// Costs from another operator ranking, from the next frame on, without retraining: each square
  /// costs its nearest feature cluster's tier (core::PreferenceOrder, linear in the tier) instead of
  /// the model's fitted head. "" goes back to the model's own costs.
  /// @throws std::invalid_argument (nothing changed) if the model carries no clusters or the order
  ///         does not rank each of them once.
  void setPreferenceOrder(const std::string& order);
  /// A configured order (the robot YAML's ~costmap/preference_order, or the one in force when a new
  /// model is loaded) applied as the costmap nodelet applies it: an order this model refuses leaves
  /// the model's own costs in force, not an earlier order. Returns why it was refused ("" when applied).
  std::string applyOrderOrOwnCosts(const std::string& order);
  /// The runtime order in force, or nullptr when the model's own costs are used.
  const core::PreferenceOrder* preferenceOrder() const { return order_.get(); }
  /// `order` parsed against `model`'s clusters, as setPreferenceOrder() applies it (the nodelet checks
  /// a request with it before anything changes). @throws std::invalid_argument as setPreferenceOrder().
  static std::shared_ptr<const core::PreferenceOrder> parseOrder(const TorchCostModel& model, const std::string& order);

  /// The costmap of one BEV (CV_8UC3, `bgr` true for OpenCV's channel order; mask CV_8UC1).
  /// @throws std::invalid_argument on a size or type mismatch, std::runtime_error if the model fails.
  CostmapFrame compute(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const;

  /// The tiler parameters a Costmapper of `model` uses for `requested`, and in `why` why the requested
  /// stride is not used ("" when it is): known when the model is loaded, before any BEV.
  static core::TilerParams resolve(const TorchCostModel& model, core::TilerParams requested, std::string& why);

 private:
  const TorchCostModel& model_;
  core::BevSpec bev_;
  std::string why_;
  core::CostmapTiler tiler_;
  core::NoveltyParams novelty_params_;
  std::unique_ptr<core::NoveltyDetector> novelty_;
  std::string novelty_why_;
  std::shared_ptr<const core::PreferenceOrder> order_;
};

}  // namespace model
}  // namespace sterling
