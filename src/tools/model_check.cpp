// model_check: loads an exported cost model with libtorch (the loader the costmap nodelet uses),
// prints its metadata and, given a raw file of N uint8 RGB patches [N, 3, H, W], their costs.
//
//   rosrun sterling model_check sterling.pt [patches.bin]
// Exit code 1 when the model does not load or breaks its contract.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

#include "sterling/model/torch_cost_model.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: model_check MODEL.pt [PATCHES.bin]\n";
    return 2;
  }
  try {
    const sterling::model::TorchCostModel model(argv[1], 1);
    const auto& i = model.info();
    std::printf("format_version %d\npatch_px %d\npatch_m %.6f\npx_per_m %.6f\nembedding_dim %d\nmethod %s\norder %s\n",
                i.format_version, i.patch_px, i.patch_m, i.px_per_m, i.embedding_dim, i.method.c_str(),
                i.preference_order.c_str());
    if (argc == 3) {
      std::ifstream f(argv[2], std::ios::binary);
      if (!f) {
        std::cerr << argv[2] << ": cannot open\n";
        return 1;
      }
      std::vector<uint8_t> data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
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
