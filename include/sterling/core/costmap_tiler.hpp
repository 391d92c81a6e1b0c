// Tiles a BEV image into the model's patch size and holds the resulting terrain costmap.
// ROS-free: the costmap nodelet and the benchmark use it.
#pragma once

#include <opencv2/core.hpp>
#include <cstdint>
#include <vector>

#include "sterling/core/camera_model.hpp"

namespace sterling {
namespace core {

/// A grid of terrain costs over a BEV's ground region. Cell (row, col) covers
/// x in [x_max - (row + 1) s, x_max - row s], y in [half_width - (col + 1) s, half_width - col s]
/// of base_link (at the BEV's time), s = cell side in m. Unseen cells hold `unseen`.
struct TerrainCostmap {
  BevSpec bev;
  int rows = 0;
  int cols = 0;
  double cell_m = 0.0;            ///< m, side of one cell (= the model's patch side)
  std::vector<float> cost;        ///< rows * cols, row-major; `unseen` where the camera saw too little
  static constexpr float kUnseen = -1.0f;

  /// Cost at a base_link point; kUnseen outside the grid or in an unseen cell.
  float at(double x, double y) const;
  bool contains(double x, double y) const;
  /// Centre of cell (row, col) in base_link.
  void cellCentre(int row, int col, double& x, double& y) const;
};

struct TilerParams {
  int patch_px = 64;                ///< px, the model's input size (from its metadata)
  double min_valid_fraction = 0.5;  ///< cells with fewer seen pixels are not evaluated
  void validate() const;            ///< throws std::invalid_argument naming the field
};

/// The cells of one BEV frame that go to the model, as a contiguous uint8 RGB [N, 3, px, px] batch.
struct TileBatch {
  std::vector<uint8_t> chw;   ///< N * 3 * px * px
  std::vector<int> cells;     ///< N cell indices (row * cols + col)
  int count() const { return static_cast<int>(cells.size()); }
};

/// A costmap laid out as a grid in the BEV's (base_link's) frame, the one place this layout is
/// written (the OccupancyGrid the costmap nodelet publishes and the planner's CostGrid both use it):
/// grid x = the BEV's x (width = rows, from the near edge), grid y = its y (height = cols, from the
/// right edge); cell (ix, iy) at index iy * width + ix. The origin is the grid's corner
/// (x_max - rows * cell, half_width - cols * cell) in the BEV's frame.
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
  double cellMetres() const { return params_.patch_px / bev_.resolution; }

  /// Cuts the valid cells of a BEV image (CV_8UC3; `bgr` true when its channel order is BGR, as
  /// OpenCV images are) into a batch. @throws std::invalid_argument on a size or type mismatch.
  TileBatch tile(const cv::Mat& bev, const cv::Mat& valid, bool bgr = true) const;

  /// The costmap of a batch's costs (cells not in the batch are unseen).
  /// @throws std::invalid_argument if costs.size() != batch.count().
  TerrainCostmap assemble(const TileBatch& batch, const std::vector<float>& costs) const;

 private:
  BevSpec bev_;
  TilerParams params_;
  int rows_ = 0, cols_ = 0;
};

}  // namespace core
}  // namespace sterling
