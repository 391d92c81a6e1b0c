// The terrain cost model exported by `python3 -m sterling export` (TorchScript), loaded with
// libtorch. ROS-free: the costmap nodelet and the tools use it; gtests can too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sterling/core/novelty.hpp"
#include "sterling/core/preference_order.hpp"

namespace sterling {
namespace model {

/// glibc malloc settings for inference. Each forward allocates tens of MB of activations; with glibc's
/// defaults (mmap threshold 128 kB, raised dynamically only after a large free) those blocks come from
/// fresh mmap pages that the kernel faults in and zeroes on every frame, and are unmapped again when
/// freed. Serving blocks below `mmap_threshold` from the heap and keeping up to `trim_threshold` of
/// free heap top mapped makes the pages reused across frames (measured in bench/runtime_bench.py:
/// the costmap step about 2x faster, see the README). Memory stays bounded: what is kept is the
/// previous frame's activations plus at most trim_threshold per arena.
struct AllocatorTuning {
  std::size_t mmap_threshold = 128u << 20;  ///< bytes, blocks at least this large are mmapped
  std::size_t trim_threshold = 256u << 20;  ///< bytes of free heap top kept before returning it to the OS
};

/// Applies `tuning` to this process's glibc malloc (mallopt M_MMAP_THRESHOLD, M_TRIM_THRESHOLD).
/// Process-wide: every nodelet of a manager shares it. Returns false where it cannot apply
/// (not glibc, or mallopt refused a value). Idempotent.
bool tuneAllocatorForInference(const AllocatorTuning& tuning = {});

/// Holds OpenBLAS's own thread pool to `threads`. Debian's libtorch calls BLAS (sgemm) through
/// libblas.so.3, which is OpenBLAS's pthread build: a pool of one worker per core, apart from
/// libtorch's OpenMP threads (at::set_num_threads does not reach it), whose idle workers spin in
/// sched_yield after every call. With 1 the calling thread does the BLAS work and the OpenMP threads
/// (`threads` of TorchCostModel) stay the only parallelism. Measured side by side in
/// bench/runtime_bench.py (the README's Benchmarks): the costmap step 25.8 -> 20.2 ms per frame on
/// two cores, and the BEV warp beside it 12.9 -> 5.2 ms; training up to a third less CPU.
/// Process-wide, idempotent. Returns false where the process has no OpenBLAS (nothing to do).
bool limitBlasThreads(int threads = 1);

/// What the model's metadata.json says about its input.
struct ModelInfo {
  int format_version = 0;
  int patch_px = 0;         ///< px, side of the square RGB patches the model takes
  double patch_m = 0.0;     ///< m, ground side of one patch
  double px_per_m = 0.0;    ///< px/m, the BEV resolution the model expects
  int embedding_dim = 0;
  int dense_stride_px = 0;  ///< px between the squares `dense` costs; 0: the model has no dense mode
  std::string preference_order;  ///< the operator's ranking it was fitted to
  std::string method;            ///< sterling, supervised, rca, ...
  core::FeatureClusters clusters;  ///< the feature clusters it was ranked by (size() 0: none, no runtime re-ranking)
  /// Training features, k and the threshold calibrated at export on held-out patches
  /// (core::NoveltyDetector); size() 0: the model does not score novelty.
  core::NoveltyBank novelty;
  std::string metadata_json;     ///< the whole metadata file
};

/// A loaded and contract-checked TorchScript cost model.
class TorchCostModel {
 public:
  /// Loads `path` and checks its contract: metadata.json present with format_version 1, a sane
  /// patch size, `forward` returning [B] costs in [0, 1] and `embed` returning [B, D] on a probe batch;
  /// when the metadata gives dense_stride_px, `dense` must exist and give forward's cost on one patch
  /// and the right output size on a larger image.
  /// @param threads intra-op threads for inference (0 = leave libtorch's setting).
  /// @param tune_allocator apply tuneAllocatorForInference() before loading (the default: the fast
  ///        path needs no environment variable); false leaves malloc as it is (benchmarks compare).
  /// @param limit_blas apply limitBlasThreads(1) before loading (the default); false leaves
  ///        OpenBLAS's pool as it is (benchmarks compare).
  /// @throws std::runtime_error naming the file and what is wrong.
  explicit TorchCostModel(const std::string& path, int threads = 0, bool tune_allocator = true,
                          bool limit_blas = true);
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
  /// The costs of `n` features (n * D values, from embed() or denseEmbed()): the model's cost head
  /// alone (`cost_of_features`), so that features and costs come from one encoder pass.
  /// @throws std::logic_error if the model has no such method (exports before novelty).
  std::vector<float> costOfFeatures(const float* features, int n) const;
  bool hasCostOfFeatures() const;
  /// The costs of every patch_px square at dense_stride_px over one uint8 RGB image [1, 3, H, W]
  /// (H, W >= patch_px): rows * cols values, row-major, rows = (H - patch_px) / stride + 1.
  /// @throws std::logic_error if the model has no dense mode, std::invalid_argument on a bad size.
  std::vector<float> denseCost(const uint8_t* chw, int height, int width, int& rows, int& cols) const;
  /// The features of the same squares: rows * cols * D values (D per square, row-major squares).
  std::vector<float> denseEmbed(const uint8_t* chw, int height, int width, int& rows, int& cols) const;

 private:
  void checkDense(const std::vector<float>& probe_costs) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  ModelInfo info_;
  std::string path_;
};

}  // namespace model
}  // namespace sterling
