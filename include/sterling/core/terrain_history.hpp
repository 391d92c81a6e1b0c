// The planner's short memory of terrain costmaps: the camera sees only the ground 0.8-5 m ahead,
// so the ground beside and under the robot (where a turning arc goes) is known only from earlier
// frames. Grids are kept in the odometry frame for `max_age` seconds and a point takes its cost
// from the newest grid that saw it. ROS-free: the planner nodelet and the benchmark use it.
#pragma once
#include <deque>
#include <vector>

#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/se2.hpp"

namespace sterling {
namespace core {

/// A cost grid placed in the odometry frame. Cell (ix, iy) covers [ix, ix + 1) x [iy, iy + 1) times
/// `resolution` in the grid frame, whose pose in odom is `origin` (the OccupancyGrid convention).
struct CostGrid {
  Pose2D origin;
  double resolution = 0.0;  ///< m per cell
  int width = 0;            ///< cells along the grid's x
  int height = 0;           ///< cells along the grid's y
  std::vector<float> cost;  ///< height * width, index iy * width + ix; negative = unseen
  double stamp = 0.0;       ///< s, time of the camera frame
  /// Cost at an odom point; negative outside the grid or in an unseen cell.
  float at(double x, double y) const;
  /// The grid of a BEV costmap taken at `base_in_odom` (same cell layout as the costmap nodelet's
  /// OccupancyGrid: x along the BEV's rows from the near edge, y along its columns from the right).
  static CostGrid fromCostmap(const TerrainCostmap& map, const Pose2D& base_in_odom, double stamp);
  void validate() const;  ///< throws std::invalid_argument on a size or resolution mismatch
};

struct TerrainHistoryParams {
  double max_age = 3.0;  ///< s, grids older than the newest by more than this are dropped (0: newest only)
  int max_grids = 50;    ///< upper bound on the grids kept
  void validate() const;
};

class TerrainHistory {
 public:
  explicit TerrainHistory(const TerrainHistoryParams& params = {});
  /// Adds a grid; a grid older than the newest one by more than a second (time went back, e.g. a
  /// replayed bag restarted) clears the memory first. @throws std::invalid_argument on a bad grid.
  void add(CostGrid grid);
  /// Cost at an odom point from the newest grid that saw it; negative when none did.
  double at(double x, double y) const;
  bool empty() const { return grids_.empty(); }
  std::size_t size() const { return grids_.size(); }
  double newestStamp() const { return grids_.empty() ? 0.0 : grids_.back().stamp; }
  void clear() { grids_.clear(); }
  const TerrainHistoryParams& params() const { return params_; }

 private:
  TerrainHistoryParams params_;
  std::deque<CostGrid> grids_;  // oldest first
};

}  // namespace core
}  // namespace sterling
