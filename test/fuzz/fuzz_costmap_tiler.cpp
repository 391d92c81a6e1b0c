// CostmapTiler tile/assemble, markInvalidCostsUnseen, toOccupancy and the costmap's queries, from
// arbitrary BEV specs, tiler parameters, images, masks, model outputs (NaN, inf, out of range) and
// batches (also ones whose cell indices did not come from this tiler). Contract: bad specs and
// mismatched inputs throw std::invalid_argument; OccupancyGrid values are -1 or 0..100.
#include <opencv2/core.hpp>
#include <algorithm>
#include <optional>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/terrain_history.hpp"

using namespace sterling;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  core::BevSpec bev;
  bev.resolution = in.real(2.0, 64.0);
  bev.x_min = in.real(-1.0, 2.0);
  bev.x_max = in.real(0.0, 6.0);
  bev.half_width = in.real(0.1, 3.0);
  core::TilerParams params;
  params.patch_px = in.integer(0, 32);
  params.min_valid_fraction = in.real(0.0, 1.0);
  std::optional<core::CostmapTiler> tiler;
  try {
    tiler.emplace(bev, params);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const int rows = tiler->rows(), cols = tiler->cols(), px = params.patch_px;
  FUZZ_CHECK(rows * px == bev.height() && cols * px == bev.width(), "%d x %d cells of %d px for %d x %d px", cols,
             rows, px, bev.width(), bev.height());
  if (static_cast<long>(bev.width()) * bev.height() > 256L * 256L) return 0;  // keep runs fast

  // The BEV image and its mask (sometimes of the wrong type or size).
  const std::uint8_t how = in.u8();
  const int type = (how & 0x30) == 0x30 ? CV_8UC1 : CV_8UC3;
  const int mask_type = (how & 0xc0) == 0xc0 ? CV_8UC3 : CV_8UC1;
  const int h = (how & 0x0c) == 0x0c ? bev.height() + 1 : bev.height();
  cv::Mat image(h, bev.width(), type, cv::Scalar::all(0));
  const std::vector<std::uint8_t> fill = in.bytes(image.total() * image.elemSize());
  if (!fill.empty()) std::memcpy(image.data, fill.data(), fill.size());
  cv::Mat valid(h, bev.width(), mask_type, cv::Scalar::all(0));
  const std::uint8_t a = in.u8(), b = in.u8();
  for (int r = 0; r < valid.rows; ++r)
    for (int c = 0; c < valid.cols * valid.channels(); ++c)
      valid.ptr<std::uint8_t>(r)[c] = ((r / 3 + c * 5 + a) % 16) < (b % 17) ? 255 : 0;
  core::TileBatch batch;
  try {
    batch = tiler->tile(image, valid, (how & 1) != 0);
    FUZZ_CHECK(type == CV_8UC3 && mask_type == CV_8UC1 && h == bev.height(), "tile accepted a bad image");
  } catch (const std::invalid_argument&) {
    FUZZ_CHECK(type != CV_8UC3 || mask_type != CV_8UC1 || h != bev.height(), "tile refused a good image");
  }
  FUZZ_CHECK(batch.chw.size() == static_cast<std::size_t>(batch.count()) * 3 * px * px, "batch of %zu bytes for %d",
             batch.chw.size(), batch.count());
  for (int i = 0; i < batch.count(); ++i) {
    const int c = batch.cells[static_cast<std::size_t>(i)];
    FUZZ_CHECK(c >= 0 && c < rows * cols && (i == 0 || c > batch.cells[static_cast<std::size_t>(i) - 1]),
               "cell %d of %d x %d", c, rows, cols);
  }
  if ((how & 0x02) && in.u8() >= 0x80) {  // a batch from elsewhere: any cell indices
    batch.cells.resize(in.u8() % 8);
    for (int& c : batch.cells) c = in.integer(-2, rows * cols + 2);
  }

  // Model outputs: any floats, sometimes the wrong count.
  std::vector<float> costs(static_cast<std::size_t>(batch.count()) + ((how & 0x0c) == 0x08 ? 1 : 0));
  for (float& c : costs) c = in.real32(-0.5f, 1.5f);
  core::TerrainCostmap map;
  try {
    map = tiler->assemble(batch, costs);
  } catch (const std::invalid_argument&) {
    return 0;  // wrong count or cells that are not this tiler's
  }
  FUZZ_CHECK(costs.size() == batch.cells.size(), "assemble accepted %zu costs for %zu cells", costs.size(),
             batch.cells.size());
  for (int c : batch.cells) FUZZ_CHECK(c >= 0 && c < rows * cols, "assemble accepted cell %d", c);
  FUZZ_CHECK(map.rows == rows && map.cols == cols && map.cost.size() == static_cast<std::size_t>(rows) * cols,
             "costmap %d x %d with %zu costs", map.rows, map.cols, map.cost.size());

  std::vector<float> marked = costs;
  const int bad = core::markInvalidCostsUnseen(marked);
  int n_bad = 0;
  for (std::size_t i = 0; i < marked.size(); ++i) {
    const bool ok = costs[i] >= 0.0f && costs[i] <= 1.0f;
    n_bad += ok ? 0 : 1;
    FUZZ_CHECK(ok ? marked[i] == costs[i] : marked[i] == core::TerrainCostmap::kUnseen, "cost %g marked %g",
               costs[i], marked[i]);
  }
  FUZZ_CHECK(bad == n_bad, "%d marked, %d invalid", bad, n_bad);

  const core::OccupancyCells occ = core::toOccupancy(map);
  FUZZ_CHECK(occ.width == rows && occ.height == cols && occ.data.size() == map.cost.size(), "grid %d x %d (%zu)",
             occ.width, occ.height, occ.data.size());
  for (std::int8_t v : occ.data) FUZZ_CHECK(v >= -1 && v <= 100, "occupancy value %d", v);

  // Queries at arbitrary points, and the planner's grid of this costmap.
  for (int i = 0; i < 4; ++i) {
    const double x = in.real(bev.x_min - 1.0, bev.x_max + 1.0), y = in.real(-bev.half_width - 1, bev.half_width + 1);
    const float c = map.at(x, y);
    if (!map.contains(x, y)) FUZZ_CHECK(c == core::TerrainCostmap::kUnseen, "outside the grid but %g", c);
  }
  core::Pose2D base;
  base.x = in.real(-50.0, 50.0);
  base.y = in.real(-50.0, 50.0);
  base.theta = in.real(-4.0, 4.0);
  const core::CostGrid grid = core::CostGrid::fromCostmap(map, base, in.real(0.0, 100.0));
  FUZZ_CHECK(grid.cost.size() == map.cost.size(), "grid of %zu cells", grid.cost.size());
  const double qx = in.real(-60.0, 60.0), qy = in.real(-60.0, 60.0);
  (void)grid.at(qx, qy);

  // The dense layout (read after everything above, so older corpus entries decode as before): any
  // stride (refused unless it divides the patch), the model's output of any size and stride.
  core::TilerParams dense_params = params;
  dense_params.stride_px = in.integer(-2, px + 2);
  std::optional<core::CostmapTiler> dense;
  try {
    dense.emplace(bev, dense_params);
    FUZZ_CHECK(dense_params.stride_px >= 0 && (dense_params.stride_px == 0 || px % dense_params.stride_px == 0),
               "stride %d accepted for %d px patches", dense_params.stride_px, px);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const int s = dense_params.stride();
  FUZZ_CHECK(dense->rows() == (bev.height() - px) / s + 1 && dense->cols() == (bev.width() - px) / s + 1,
             "%d x %d dense cells", dense->rows(), dense->cols());
  const int model_stride = in.integer(-1, px + 1), dr = in.integer(-1, 300), dc = in.integer(-1, 300);
  // in.integer may return any value (raw tags): the harness's own buffer stays small.
  std::vector<float> out(static_cast<std::size_t>(std::clamp(dr, 0, 300)) * static_cast<std::size_t>(std::clamp(dc, 0, 300)) +
                         (in.u8() & 1));
  for (float& c : out) c = in.real32(-0.5f, 1.5f);
  try {
    const core::TerrainCostmap dm = dense->assembleDense(out, dr, dc, model_stride, valid);
    FUZZ_CHECK(dm.cost.size() == static_cast<std::size_t>(dense->rows()) * dense->cols(), "dense costmap of %zu",
               dm.cost.size());
    FUZZ_CHECK(model_stride > 0 && s % model_stride == 0 && dr == (bev.height() - px) / model_stride + 1,
               "assembleDense accepted model stride %d, %d rows", model_stride, dr);
    for (int i = 0; i < 4; ++i) {
      const double x = in.real(bev.x_min - 1.0, bev.x_max + 1.0), y = in.real(-bev.half_width - 1, bev.half_width + 1);
      if (!dm.contains(x, y)) FUZZ_CHECK(dm.at(x, y) == core::TerrainCostmap::kUnseen, "outside the dense grid");
    }
    for (std::int8_t v : core::toOccupancy(dm).data) FUZZ_CHECK(v >= -1 && v <= 100, "dense occupancy value %d", v);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
