// The terrain cost model exported by `python3 -m sterling export` (TorchScript), loaded with
// libtorch. ROS-free: the costmap nodelet and the tools use it; gtests can too.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sterling {
namespace model {

/// What the model's metadata.json says about its input.
struct ModelInfo {
  int format_version = 0;
  int patch_px = 0;         ///< px, side of the square RGB patches the model takes
  double patch_m = 0.0;     ///< m, ground side of one patch
  double px_per_m = 0.0;    ///< px/m, the BEV resolution the model expects
  int embedding_dim = 0;
  std::string preference_order;  ///< the operator's ranking it was fitted to
  std::string method;            ///< sterling, supervised, rca, ...
  std::string metadata_json;     ///< the whole metadata file
};

/// A loaded and contract-checked TorchScript cost model.
class TorchCostModel {
 public:
  /// Loads `path` and checks its contract: metadata.json present with format_version 1, a sane
  /// patch size, `forward` returning [B] costs in [0, 1] and `embed` returning [B, D] on a probe batch.
  /// @param threads intra-op threads for inference (0 = leave libtorch's setting).
  /// @throws std::runtime_error naming the file and what is wrong.
  explicit TorchCostModel(const std::string& path, int threads = 0);
  ~TorchCostModel();
  TorchCostModel(const TorchCostModel&) = delete;
  TorchCostModel& operator=(const TorchCostModel&) = delete;

  const ModelInfo& info() const { return info_; }
  const std::string& path() const { return path_; }

  /// Costs in [0, 1] for `batch` uint8 RGB patches laid out [B, 3, H, W] (H = W = patch_px),
  /// one batched forward with gradients off. @throws std::invalid_argument on a size mismatch.
  std::vector<float> cost(const uint8_t* chw, int batch) const;
  /// [B * D] features of the same input.
  std::vector<float> embed(const uint8_t* chw, int batch) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  ModelInfo info_;
  std::string path_;
};

}  // namespace model
}  // namespace sterling
