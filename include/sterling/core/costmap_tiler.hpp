// Tiles a BEV image into the model's patch size and holds the resulting terrain costmap.
// ROS-free: the costmap nodelet and the benchmark use it.
#pragma once

#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "sterling/core/camera_model.hpp"

namespace sterling {
namespace core {

/// A grid of terrain costs over a BEV's ground region. Cell (row, col) covers
/// x in [x_max - o - (row + 1) s, x_max - o - row s], y in [half_width - o - (col + 1) s, half_width - o - col s]
/// of base_link (at the BEV's time), s = cell side, o = offset (m). Each cell holds the cost of the
/// window_m square centred on it: tiled, the cells are the model's patches (s = window, o = 0); dense,
/// the squares overlap (s < window) and the grid starts o = (window - s) / 2 in from the BEV's far and
/// left edges, where the first whole square is. Unseen cells hold `kUnseen`.
struct TerrainCostmap {
  BevSpec bev;
  int rows = 0;
  int cols = 0;
  double cell_m = 0.0;            ///< m, side of one cell (the stride between costed squares)
  double window_m = 0.0;          ///< m, side of the ground square each cost is for (the model's patch)
  double offset_m = 0.0;          ///< m, from the BEV's x_max and half_width edges to the grid
  std::vector<float> cost;        ///< rows * cols, row-major; `unseen` where the camera saw too little
  /// rows * cols flags, 1 where the terrain is novel (core::NoveltyDetector; its cost is then the
  /// novel cost); empty when novelty is not scored.
  std::vector<uint8_t> novel;
  static constexpr float kUnseen = -1.0f;

  bool isNovel(int row, int col) const {
    return !novel.empty() && novel[static_cast<std::size_t>(row) * cols + col] != 0;
  }

  /// Cost at a base_link point; kUnseen outside the grid or in an unseen cell.
  float at(double x, double y) const;
  bool contains(double x, double y) const;
  /// Centre of cell (row, col) in base_link.
  void cellCentre(int row, int col, double& x, double& y) const;
};

struct TilerParams {
  int patch_px = 64;                ///< px, the model's input size (from its metadata)
  double min_valid_fraction = 0.5;  ///< squares with a smaller share of seen pixels are unseen
  /// px between the centres of the costed squares. 0 (or patch_px): tiling, the cells are the
  /// patches, each one model forward on its own. A divisor of patch_px below it: dense, every cell
  /// holds the cost of the patch_px square centred on it (e.g. 16 px = 0.125 m cells for 64 px /
  /// 0.5 m patches), computed by the model's fully convolutional `dense` method over the whole BEV
  /// (or by tile() as overlapping patches, the exact per-patch reference).
  int stride_px = 0;
  int stride() const { return stride_px > 0 ? stride_px : patch_px; }
  bool dense() const { return stride() < patch_px; }
  void validate() const;            ///< throws std::invalid_argument naming the field
};

/// The tiler settings a costmap uses with a model: the requested stride (`requested.stride_px`, 0 =
/// tiling) when the model's dense mode (`model_dense_stride_px` px, 0 = none) can give it, else tiling
/// with `why` saying why not (empty when the request stands). The costmap nodelet and the benchmark
/// both decide through this.
TilerParams tilerParamsFor(const TilerParams& requested, int model_dense_stride_px, std::string& why);

/// True when a BEV of `bev_px_per_m` can be costed by a model whose patches are `model_px_per_m`
/// (patch_px / patch_m; equal within 1e-6 relative): a patch of another scale is another terrain
/// size to the model. False with `why` (both resolutions) otherwise: the costmap nodelet refuses
/// such BEVs, and the benchmark such a model for the robot file.
bool bevMatchesModelResolution(double bev_px_per_m, double model_px_per_m, std::string& why);

/// The cells of one BEV frame that go to the model, as a contiguous uint8 RGB [N, 3, px, px] batch
/// (in dense layout the squares overlap: the exact per-patch reference of the dense costs).
struct TileBatch {
  std::vector<uint8_t> chw;   ///< N * 3 * px * px
  std::vector<int> cells;     ///< N cell indices (row * cols + col)
  int count() const { return static_cast<int>(cells.size()); }
};

/// A costmap laid out as a grid in the BEV's (base_link's) frame, the one place this layout is
/// written (the OccupancyGrid the costmap nodelet publishes and the planner's CostGrid both use it):
/// grid x = the BEV's x (width = rows, from the near edge), grid y = its y (height = cols, from the
/// right edge); cell (ix, iy) at index iy * width + ix. The origin is the grid's corner
/// (x_max - offset - rows * cell, half_width - offset - cols * cell) in the BEV's frame.
template <typename T>
struct BaseFrameCells {
  double origin_x = 0.0, origin_y = 0.0;  ///< m
  double resolution = 0.0;                ///< m per cell
  int width = 0, height = 0;
  std::vector<T> data;
};
/// Costs as they are (kUnseen stays kUnseen).
BaseFrameCells<float> toBaseFrame(const TerrainCostmap& map);

/// As nav_msgs/OccupancyGrid cells: round(100 * cost) in 0..100, -1 unseen (or invalid).
using OccupancyCells = BaseFrameCells<int8_t>;
OccupancyCells toOccupancy(const TerrainCostmap& map);

/// Model outputs that are not finite or outside [0, 1] become kUnseen (never a wrapped int8 or a
/// NaN that reads as "unseen" by accident); returns how many there were.
int markInvalidCostsUnseen(std::vector<float>& costs);

class CostmapTiler {
 public:
  /// @throws std::invalid_argument if the BEV does not split into whole patches.
  CostmapTiler(const BevSpec& bev, const TilerParams& params);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  const TilerParams& params() const { return params_; }
  double cellMetres() const { return params_.stride() / bev_.resolution; }
  double offsetMetres() const { return 0.5 * (params_.patch_px - params_.stride()) / bev_.resolution; }

  /// Cuts the valid cells of a BEV image (CV_8UC3; `bgr` true when its channel order is BGR, as
  /// OpenCV images are) into a batch. @throws std::invalid_argument on a size or type mismatch.
  TileBatch tile(const cv::Mat& bev, const cv::Mat& valid, bool bgr = true) const;

  /// The costmap of a batch's costs (cells not in the batch are unseen).
  /// @throws std::invalid_argument if costs.size() != batch.count().
  TerrainCostmap assemble(const TileBatch& batch, const std::vector<float>& costs) const;

  /// The whole BEV as one uint8 RGB [1, 3, H, W] image, the input of the model's `dense` method.
  std::vector<uint8_t> wholeImage(const cv::Mat& bev, bool bgr = true) const;
  /// The costmap of the model's dense output: `dense` is [dense_rows, dense_cols] row-major, the cost
  /// of the patch_px square at every model_stride_px px ((H - patch_px) / model_stride_px + 1 rows);
  /// the cells take every stride_px / model_stride_px-th of them, and squares the camera saw less than
  /// min_valid_fraction of are unseen. @throws std::invalid_argument if the sizes do not fit.
  TerrainCostmap assembleDense(const std::vector<float>& dense, int dense_rows, int dense_cols, int model_stride_px,
                               const cv::Mat& valid) const;

 private:
  TerrainCostmap emptyMap() const;
  int seenPixelsNeeded() const;

  BevSpec bev_;
  TilerParams params_;
  int rows_ = 0, cols_ = 0;
};

}  // namespace core
}  // namespace sterling
