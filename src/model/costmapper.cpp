#include "sterling/model/costmapper.hpp"

namespace sterling {
namespace model {

core::TilerParams Costmapper::resolve(const TorchCostModel& model, core::TilerParams requested, std::string& why) {
  requested.patch_px = model.info().patch_px;
  const core::TilerParams p = core::tilerParamsFor(requested, model.info().dense_stride_px, why);
  p.validate();
  return p;
}

Costmapper::Costmapper(const TorchCostModel& model, const core::BevSpec& bev, core::TilerParams requested,
                       core::NoveltyParams novelty)
    : model_(model), bev_(bev), tiler_(bev, resolve(model, requested, why_)), novelty_params_(novelty) {
  novelty_params_.validate();
  if (!novelty_params_.enabled) return;
  const ModelInfo& info = model.info();
  if (info.novelty.size() == 0)
    novelty_why_ = model.path() + " carries no novelty bank (method '" + info.method +
                   "'; a STERLING export of this version does): unseen terrain costs as the features it resembles";
  else
    novelty_ = std::make_unique<core::NoveltyDetector>(info.novelty);
}

std::shared_ptr<const core::PreferenceOrder> Costmapper::parseOrder(const TorchCostModel& model, const std::string& order) {
  const core::FeatureClusters& clusters = model.info().clusters;
  if (clusters.size() == 0)
    throw std::invalid_argument(model.path() + " carries no feature clusters (method '" + model.info().method +
                                "'; a STERLING export of this version does): its costs cannot be re-ranked at runtime");
  return std::make_shared<const core::PreferenceOrder>(core::PreferenceOrder::parse(order, clusters));
}

void Costmapper::setPreferenceOrder(const std::string& order) {
  order_ = order.empty() ? nullptr : parseOrder(model_, order);
}

std::string Costmapper::applyOrderOrOwnCosts(const std::string& order) {
  try {
    setPreferenceOrder(order);
    return "";
  } catch (const std::exception& e) {  // parseOrder's std::invalid_argument
    order_.reset();
    return e.what();
  }
}

CostmapFrame Costmapper::compute(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const {
  const bool dense = tiler_.params().dense();
  core::TileBatch batch;
  int rows = 0, cols = 0;
  std::vector<float> costs, features;
  int n = 0;
  if (order_ || novelty_) {  // one encoder pass: the features, then their costs
    if (dense) {
      features = model_.denseEmbed(tiler_.wholeImage(bev, bgr).data(), bev.rows, bev.cols, rows, cols);
      n = rows * cols;
    } else {
      batch = tiler_.tile(bev, valid, bgr);
      features = model_.embed(batch.chw.data(), batch.count());
      n = batch.count();
    }
    // The runtime order: each square costs its nearest cluster's tier; else the model's fitted head.
    costs = order_ ? core::costsByCluster(features.data(), n, model_.info().clusters, order_->clusterCosts())
                   : model_.costOfFeatures(features.data(), n);
  } else if (dense) {
    costs = model_.denseCost(tiler_.wholeImage(bev, bgr).data(), bev.rows, bev.cols, rows, cols);
  } else {
    batch = tiler_.tile(bev, valid, bgr);
    costs = model_.cost(batch.chw.data(), batch.count());
  }
  CostmapFrame out;
  // Checked every frame, not only at load: a model can pass the probe and still return NaN or costs
  // outside [0, 1] on real images.
  out.invalid = core::markInvalidCostsUnseen(costs);
  out.evaluated = static_cast<int>(costs.size());
  const auto assemble = [&](const std::vector<float>& values) {
    return dense ? tiler_.assembleDense(values, rows, cols, model_.info().dense_stride_px, valid)
                 : tiler_.assemble(batch, values);
  };
  std::vector<uint8_t> flags;
  if (novelty_) flags = novelty_->apply(features.data(), n, static_cast<float>(novelty_params_.novel_cost), costs);
  out.map = assemble(costs);
  if (novelty_) {
    // The flags go through the same layout as the costs (dense: every k-th square, unseen masked).
    const core::TerrainCostmap flag_map = assemble(std::vector<float>(flags.begin(), flags.end()));
    out.map.novel.resize(flag_map.cost.size());
    for (std::size_t i = 0; i < flag_map.cost.size(); ++i) {
      out.map.novel[i] = flag_map.cost[i] > 0.5f && out.map.cost[i] >= 0.0f;
      out.novel += out.map.novel[i];
    }
  }
  return out;
}

}  // namespace model
}  // namespace sterling
