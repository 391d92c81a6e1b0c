#include "sterling/model/costmapper.hpp"

namespace sterling {
namespace model {

core::TilerParams Costmapper::resolve(const TorchCostModel& model, core::TilerParams requested, std::string& why) {
  requested.patch_px = model.info().patch_px;
  requested.validate();  // a stride that does not divide the patch is refused here, with its value
  return core::tilerParamsFor(requested, model.info().dense_stride_px, why);
}

Costmapper::Costmapper(const TorchCostModel& model, const core::BevSpec& bev, core::TilerParams requested)
    : model_(model), bev_(bev), tiler_(bev, resolve(model, requested, why_)) {}

void Costmapper::setPreferenceOrder(const std::string& order) {
  if (order.empty()) {
    order_.reset();
    cluster_costs_.clear();
    return;
  }
  const core::FeatureClusters& clusters = model_.info().clusters;
  if (clusters.size() == 0)
    throw std::invalid_argument(model_.path() + " carries no feature clusters (method '" + model_.info().method +
                                "'; a STERLING export of this version does): its costs cannot be re-ranked at runtime");
  auto parsed = std::make_shared<const core::PreferenceOrder>(core::PreferenceOrder::parse(order, clusters));
  cluster_costs_ = parsed->clusterCosts();
  order_ = std::move(parsed);
}

CostmapFrame Costmapper::compute(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const {
  CostmapFrame out;
  const core::FeatureClusters& clusters = model_.info().clusters;
  if (tiler_.params().dense()) {
    int rows = 0, cols = 0;
    const std::vector<uint8_t> whole = tiler_.wholeImage(bev, bgr);
    std::vector<float> costs;
    if (order_) {
      const std::vector<float> f = model_.denseEmbed(whole.data(), bev.rows, bev.cols, rows, cols);
      costs = core::costsByCluster(f.data(), rows * cols, clusters, cluster_costs_);
    } else {
      costs = model_.denseCost(whole.data(), bev.rows, bev.cols, rows, cols);
    }
    // Checked every frame, not only at load: a model can pass the probe and still return NaN or
    // costs outside [0, 1] on real images.
    out.invalid = core::markInvalidCostsUnseen(costs);
    out.evaluated = static_cast<int>(costs.size());
    out.map = tiler_.assembleDense(costs, rows, cols, model_.info().dense_stride_px, valid);
  } else {
    const core::TileBatch batch = tiler_.tile(bev, valid, bgr);
    std::vector<float> costs;
    if (order_) {
      const std::vector<float> f = model_.embed(batch.chw.data(), batch.count());
      costs = core::costsByCluster(f.data(), batch.count(), clusters, cluster_costs_);
    } else {
      costs = model_.cost(batch.chw.data(), batch.count());
    }
    out.invalid = core::markInvalidCostsUnseen(costs);
    out.evaluated = batch.count();
    out.map = tiler_.assemble(batch, costs);
  }
  return out;
}

}  // namespace model
}  // namespace sterling
