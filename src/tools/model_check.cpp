// model_check: loads an exported cost model with libtorch (the loader the costmap nodelet uses),
// prints its metadata and, given a raw file of N uint8 RGB patches [N, 3, H, W], their costs; with
// --dense H W, the file is one uint8 RGB image [3, H, W] and the costs are its dense costmap
// (`dense row col cost` lines, one per patch-sized square at the model's dense stride).
//
//   rosrun sterling model_check sterling.pt [patches.bin]
//   rosrun sterling model_check sterling.pt --dense 640 640 bev.bin
// Exit code 1 when the model does not load or breaks its contract.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "sterling/model/torch_cost_model.hpp"

int main(int argc, char** argv) {
  const bool dense = argc == 6 && std::string(argv[2]) == "--dense";
  if (!(argc == 2 || argc == 3 || dense)) {
    std::cerr << "usage: model_check MODEL.pt [PATCHES.bin | --dense HEIGHT WIDTH IMAGE.bin]\n";
    return 2;
  }
  const char* data_path = dense ? argv[5] : (argc == 3 ? argv[2] : nullptr);
  try {
    const sterling::model::TorchCostModel model(argv[1], 1);
    const auto& i = model.info();
    std::printf("format_version %d\npatch_px %d\npatch_m %.6f\npx_per_m %.6f\nembedding_dim %d\ndense_stride_px %d\n"
                "method %s\norder %s\n",
                i.format_version, i.patch_px, i.patch_m, i.px_per_m, i.embedding_dim, i.dense_stride_px,
                i.method.c_str(), i.preference_order.c_str());
    std::printf("novelty_bank %d\nnovelty_k %d\nnovelty_threshold %.6f\n", i.novelty.size(), i.novelty.k,
                static_cast<double>(i.novelty.threshold));
    if (data_path) {
      std::ifstream f(data_path, std::ios::binary);
      if (!f) {
        std::cerr << data_path << ": cannot open\n";
        return 1;
      }
      std::vector<uint8_t> data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      if (dense) {
        const long h = std::strtol(argv[3], nullptr, 10), w = std::strtol(argv[4], nullptr, 10);
        if (h < 1 || w < 1 || h > 8192 || w > 8192 || data.size() != static_cast<std::size_t>(3 * h * w)) {
          std::cerr << data_path << ": size " << data.size() << " is not one 3 x " << argv[3] << " x " << argv[4]
                    << " uint8 image (height and width in [1, 8192])\n";
          return 1;
        }
        int rows = 0, cols = 0;
        const auto costs = model.denseCost(data.data(), static_cast<int>(h), static_cast<int>(w), rows, cols);
        for (int r = 0; r < rows; ++r)
          for (int c = 0; c < cols; ++c) std::printf("dense %d %d %.8f\n", r, c, costs[static_cast<std::size_t>(r) * cols + c]);
        return 0;
      }
      const std::size_t per = 3u * i.patch_px * i.patch_px;
      if (data.size() % per != 0) {
        std::cerr << argv[2] << ": size " << data.size() << " is not a multiple of one patch (" << per << " bytes)\n";
        return 1;
      }
      const auto costs = model.cost(data.data(), static_cast<int>(data.size() / per));
      for (float c : costs) std::printf("cost %.8f\n", c);
    }
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
