// The model reader: TorchCostModel loading arbitrary bytes as a TorchScript file. Two kinds of
// input:
//   - starting with "PK" (a zip, as TorchScript archives are): the bytes are the file;
//   - anything else: the bytes are the metadata.json of an otherwise valid model (the tiny seed
//     model, saved again with that metadata), so that our metadata checks are fuzzed behind the
//     archive's CRCs.
// Contract: the constructor succeeds or throws std::runtime_error naming the file, never crashes;
// a loaded model's info is within the checked ranges and cost() gives one value per patch.
#include <ATen/Parallel.h>
#include <torch/script.h>

#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "fuzz_common.hpp"
#include "sterling/model/torch_cost_model.hpp"

using namespace sterling;

namespace {

std::string g_path;
std::optional<torch::jit::Module> g_seed;

void removeFile() { std::remove(g_path.c_str()); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* tmp = std::getenv("TMPDIR");
  g_path = std::string(tmp && *tmp ? tmp : "/tmp") + "/sterling_fuzz_model_" + std::to_string(getpid()) + ".pt";
  std::atexit(removeFile);
  at::set_num_threads(1);
  g_seed = torch::jit::load(STERLING_TEST_MODEL);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size >= 2 && data[0] == 'P' && data[1] == 'K') {
    std::ofstream(g_path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), size);
  } else {
    g_seed->save(g_path, {{"metadata.json", std::string(reinterpret_cast<const char*>(data), size)}});
  }
  try {
    const model::TorchCostModel m(g_path, 1);
    const model::ModelInfo& i = m.info();
    FUZZ_CHECK(i.format_version == 1, "format_version %d accepted", i.format_version);
    FUZZ_CHECK(i.patch_px >= 8 && i.patch_px <= 512, "patch_px %d accepted", i.patch_px);
    FUZZ_CHECK(i.patch_m > 0.0, "patch_m %g accepted", i.patch_m);
    FUZZ_CHECK(i.embedding_dim > 0, "embedding_dim %d accepted", i.embedding_dim);
    const std::vector<std::uint8_t> patch(3 * static_cast<std::size_t>(i.patch_px) * i.patch_px, 128);
    const std::vector<float> c = m.cost(patch.data(), 1);
    FUZZ_CHECK(c.size() == 1, "%zu costs for one patch", c.size());
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(std::string(e.what()).rfind(g_path, 0) == 0, "error does not name the file: %s", e.what());
  }
  return 0;
}
