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

CostmapFrame Costmapper::compute(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const {
  CostmapFrame out;
  if (tiler_.params().dense()) {
    int rows = 0, cols = 0;
    std::vector<float> costs = model_.denseCost(tiler_.wholeImage(bev, bgr).data(), bev.rows, bev.cols, rows, cols);
    // Checked every frame, not only at load: a model can pass the probe and still return NaN or
    // costs outside [0, 1] on real images.
    out.invalid = core::markInvalidCostsUnseen(costs);
    out.evaluated = static_cast<int>(costs.size());
    out.map = tiler_.assembleDense(costs, rows, cols, model_.info().dense_stride_px, valid);
  } else {
    const core::TileBatch batch = tiler_.tile(bev, valid, bgr);
    std::vector<float> costs = model_.cost(batch.chw.data(), batch.count());
    out.invalid = core::markInvalidCostsUnseen(costs);
    out.evaluated = batch.count();
    out.map = tiler_.assemble(batch, costs);
  }
  return out;
}

}  // namespace model
}  // namespace sterling
