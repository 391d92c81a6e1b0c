#include "sterling/model/torch_cost_model.hpp"

#include <ATen/Parallel.h>
#include <torch/script.h>

#include <dlfcn.h>

#include <cmath>
#include <climits>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace model {

struct TorchCostModel::Impl {
  mutable torch::jit::Module module;
};

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

// An int field of metadata.json. nlohmann's get<int>() casts any number, and a double outside int's
// range (1e300) makes that cast undefined behaviour (UBSan): only integers in range are accepted.
int intField(const nlohmann::json& v, const char* key) {
  const double d = v.is_number() ? v.get<double>() : 0.5;
  if (!v.is_number() || !(d >= -2147483648.0 && d <= 2147483647.0) || d != std::floor(d))
    throw std::invalid_argument(std::string(key) + " must be an integer in int range, got " + v.dump());
  return static_cast<int>(d);
}

}  // namespace

bool tuneAllocatorForInference(const AllocatorTuning& tuning) {
#if defined(__GLIBC__)
  if (tuning.mmap_threshold > static_cast<std::size_t>(INT_MAX) || tuning.trim_threshold > static_cast<std::size_t>(INT_MAX))
    return false;
  // Setting either value also turns off glibc's dynamic threshold, so the behaviour no longer depends
  // on whether some earlier large free happened to raise it (why Python looked fast after rendering).
  const bool a = mallopt(M_MMAP_THRESHOLD, static_cast<int>(tuning.mmap_threshold)) == 1;
  const bool b = mallopt(M_TRIM_THRESHOLD, static_cast<int>(tuning.trim_threshold)) == 1;
  return a && b;
#else
  (void)tuning;
  return false;
#endif
}

bool limitBlasThreads(int threads) {
  if (threads < 1) return false;
  using SetThreads = void (*)(int);
  // libopenblas.so.0 is already loaded (libtorch -> libblas.so.3 -> libopenblas.so.0): RTLD_NOLOAD
  // finds it even when a nodelet was dlopened RTLD_LOCAL and the symbol is not in the global scope.
  void* handle = dlopen("libopenblas.so.0", RTLD_NOW | RTLD_NOLOAD);
  void* sym = dlsym(handle ? handle : RTLD_DEFAULT, "openblas_set_num_threads");
  if (handle) dlclose(handle);  // drops the reference NOLOAD took; the library stays loaded
  if (!sym) return false;
  reinterpret_cast<SetThreads>(sym)(threads);
  return true;
}

TorchCostModel::TorchCostModel(const std::string& path, int threads, bool tune_allocator, bool limit_blas)
    : impl_(new Impl), path_(path) {
  if (tune_allocator) tuneAllocatorForInference();
  if (limit_blas) limitBlasThreads(1);
  if (threads > 0) at::set_num_threads(threads);
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""}};
  try {
    impl_->module = torch::jit::load(path, torch::kCPU, extra);
  } catch (const c10::Error& e) {
    fail(path, std::string("cannot load the TorchScript model: ") + e.what_without_backtrace());
  } catch (const std::exception& e) {  // e.g. a TorchScript compile error in a damaged archive (found by fuzzing)
    fail(path, std::string("cannot load the TorchScript model: ") + e.what());
  }
  impl_->module.eval();
  const std::string& meta = extra["metadata.json"];
  if (meta.empty()) fail(path, "no metadata.json in the archive (export it with `python3 -m sterling export`)");
  nlohmann::json j;
  bool novelty_meta = false;
  try {
    j = nlohmann::json::parse(meta);
    info_.format_version = intField(j.at("format_version"), "format_version");
    info_.patch_px = intField(j.at("patch_px"), "patch_px");
    info_.patch_m = j.at("patch_m").get<double>();
    info_.px_per_m = j.value("px_per_m", info_.patch_px / info_.patch_m);
    info_.embedding_dim = j.contains("embedding_dim") ? intField(j["embedding_dim"], "embedding_dim") : 64;
    info_.dense_stride_px = j.contains("dense_stride_px") ? intField(j["dense_stride_px"], "dense_stride_px") : 0;
    info_.preference_order = j.value("preference_order", std::string());
    info_.method = j.value("method", std::string());
    if (j.contains("clusters") && !j["clusters"].is_null()) {
      const auto& c = j["clusters"];
      const auto& centers = c.at("centers");
      info_.clusters.dim = centers.empty() ? 0 : static_cast<int>(centers.at(0).size());
      for (const auto& row : centers) {
        if (static_cast<int>(row.size()) != info_.clusters.dim) throw std::invalid_argument("clusters.centers rows differ in length");
        for (const auto& v : row) info_.clusters.centers.push_back(v.get<float>());
      }
      if (c.contains("terrains") && !c["terrains"].is_null())
        for (const auto& n : c["terrains"]) info_.clusters.names.push_back(n.get<std::string>());
      info_.clusters.validate();
    }
    if (j.contains("novelty") && !j["novelty"].is_null()) {
      const auto& n = j["novelty"];
      novelty_meta = true;
      info_.novelty.k = intField(n.at("k"), "novelty.k");
      info_.novelty.threshold = n.at("threshold").get<float>();
    }
  } catch (const std::exception& e) {
    fail(path, std::string("bad metadata.json: ") + e.what());
  }
  info_.metadata_json = meta;
  if (info_.format_version != 1)
    fail(path, "metadata format_version " + std::to_string(info_.format_version) + " (this build reads 1)");
  if (info_.patch_px < 8 || info_.patch_px > 512) fail(path, "patch_px " + std::to_string(info_.patch_px) + " out of [8, 512]");
  if (!(info_.patch_m > 0.0)) fail(path, "patch_m must be > 0");
  // The resolution is checked against every BEV: an inf (patch_m 5e-324) passed any BEV, a negative
  // one refused all of them after a reload that reported success.
  {
    const double implied = info_.patch_px / info_.patch_m;
    if (!(std::isfinite(info_.px_per_m) && info_.px_per_m > 0.0 && info_.px_per_m <= 10000.0))
      fail(path, "px_per_m " + std::to_string(info_.px_per_m) + " out of (0, 10000] px/m (patch_px " +
                     std::to_string(info_.patch_px) + ", patch_m " + std::to_string(info_.patch_m) + ")");
    if (std::abs(info_.px_per_m - implied) > 1e-3 * implied)
      fail(path, "px_per_m " + std::to_string(info_.px_per_m) + " disagrees with patch_px / patch_m = " +
                     std::to_string(implied) + " px/m");
  }
  if (info_.embedding_dim < 1 || info_.embedding_dim > 65536)  // 2 * INT_MAX overflowed the check below
    fail(path, "embedding_dim " + std::to_string(info_.embedding_dim) + " out of [1, 65536]");
  if (!impl_->module.find_method("embed")) fail(path, "the model has no `embed` method");
  // Probe: two patches (black and white) must give two finite costs in [0, 1] and [2, D] features.
  std::vector<uint8_t> probe(2 * 3 * info_.patch_px * info_.patch_px, 0);
  std::fill(probe.begin() + probe.size() / 2, probe.end(), 255);
  std::vector<float> c;
  std::vector<float> e;
  try {
    c = cost(probe.data(), 2);
    e = embed(probe.data(), 2);
  } catch (const c10::Error& err) {
    fail(path, std::string("the model fails on a probe batch: ") + err.what_without_backtrace());
  } catch (const std::exception& err) {
    // cost() and embed() name the file themselves (their shape checks): say it once.
    std::string what = err.what();
    if (what.rfind(path_ + ": ", 0) == 0) what.erase(0, path_.size() + 2);
    fail(path, "the model fails on a probe batch: " + what);
  }
  for (float v : c)
    if (!(v >= 0.0f && v <= 1.0f)) fail(path, "forward returned a cost outside [0, 1] on the probe batch");
  if (info_.dense_stride_px != 0) checkDense(c);
  if (novelty_meta) {
    if (!hasCostOfFeatures() || !impl_->module.find_method("novelty_bank_features"))
      fail(path, "metadata gives novelty but the model has no `cost_of_features` / `novelty_bank_features` method");
    try {
      torch::NoGradGuard no_grad;
      const torch::Tensor b =
          impl_->module.get_method("novelty_bank_features")({}).toTensor().to(torch::kFloat32).contiguous();
      if (b.dim() != 2 || b.size(1) != info_.embedding_dim)
        fail(path, "novelty_bank_features is not [N, " + std::to_string(info_.embedding_dim) + "]");
      info_.novelty.dim = info_.embedding_dim;
      info_.novelty.bank.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
      info_.novelty.validate(true);  // a model whose novelty cannot be scored is refused at load
    } catch (const c10::Error& err) {
      fail(path, std::string("novelty_bank_features fails: ") + err.what_without_backtrace());
    } catch (const std::invalid_argument& err) {
      fail(path, std::string("bad novelty: ") + err.what());
    }
    std::vector<float> again;
    try {
      again = costOfFeatures(e.data(), 2);
    } catch (const std::exception& err) {
      fail(path, std::string("cost_of_features fails on the probe features: ") + err.what());
    }
    for (int i = 0; i < 2; ++i)
      if (!(std::abs(again[static_cast<std::size_t>(i)] - c[static_cast<std::size_t>(i)]) <= 1e-4f))
        fail(path, "cost_of_features(embed(x)) gives " + std::to_string(again[static_cast<std::size_t>(i)]) +
                       ", forward(x) " + std::to_string(c[static_cast<std::size_t>(i)]));
  }
  if (info_.clusters.size() > 0 && info_.clusters.dim != info_.embedding_dim)
    fail(path, "metadata clusters have " + std::to_string(info_.clusters.dim) + "-d centres, the features are " +
                   std::to_string(info_.embedding_dim) + "-d");
}

void TorchCostModel::checkDense(const std::vector<float>& probe_costs) const {
  const int px = info_.patch_px, s = info_.dense_stride_px;
  if (s < 1 || s > px || px % s != 0)
    fail(path_, "dense_stride_px " + std::to_string(s) + " does not divide patch_px " + std::to_string(px));
  if (!impl_->module.find_method("dense")) fail(path_, "metadata gives dense_stride_px but the model has no `dense` method");
  // One white patch must cost what forward says; a patch-and-a-stride wide image must give 1 x 2
  // costs (denseCost throws, naming the file, when the shape is not the one the stride implies).
  std::vector<uint8_t> img(3 * static_cast<std::size_t>(px) * (px + s), 255);
  int rows = 0, cols = 0;
  std::vector<float> one;
  try {
    one = denseCost(img.data(), px, px, rows, cols);
    denseCost(img.data(), px, px + s, rows, cols);
  } catch (const c10::Error& err) {
    fail(path_, std::string("dense fails on a probe image: ") + err.what_without_backtrace());
  }
  if (!(std::abs(one[0] - probe_costs[1]) <= 1e-4f))
    fail(path_, "dense on one patch gives " + std::to_string(one[0]) + ", forward " + std::to_string(probe_costs[1]));
}

TorchCostModel::~TorchCostModel() = default;

static torch::Tensor wrap(const uint8_t* chw, int batch, int px) {
  if (batch < 0) throw std::invalid_argument("batch must be >= 0");
  return torch::from_blob(const_cast<uint8_t*>(chw), {batch, 3, px, px}, torch::kUInt8);
}

std::vector<float> TorchCostModel::cost(const uint8_t* chw, int batch) const {
  if (batch == 0) return {};
  torch::NoGradGuard no_grad;
  const torch::Tensor out = impl_->module.forward({wrap(chw, batch, info_.patch_px)}).toTensor().contiguous();
  if (out.dim() != 1 || out.size(0) != batch) {
    std::ostringstream os;
    os << path_ << ": forward returned shape " << out.sizes() << ", expected [" << batch << "]";
    throw std::runtime_error(os.str());
  }
  const torch::Tensor f = out.to(torch::kFloat32);
  return std::vector<float>(f.data_ptr<float>(), f.data_ptr<float>() + batch);
}

namespace {
// One dense method's output as [1, rows, cols(, D)] floats, after checking its shape.
std::vector<float> runDense(torch::jit::Module& module, const std::string& path, const char* method, int patch_px,
                            int stride, const uint8_t* chw, int height, int width, int& rows, int& cols, int depth) {
  if (stride == 0) throw std::logic_error(path + ": the model has no dense mode (export it again with this version)");
  if (height < patch_px || width < patch_px)
    throw std::invalid_argument("dense: a " + std::to_string(width) + " x " + std::to_string(height) +
                                " px image is smaller than one " + std::to_string(patch_px) + " px patch");
  if (depth > 0 && !module.find_method(method))
    throw std::logic_error(path + ": the model has no `" + method + "` method (export it again with this version)");
  torch::NoGradGuard no_grad;
  const torch::Tensor in = torch::from_blob(const_cast<uint8_t*>(chw), {1, 3, height, width}, torch::kUInt8);
  const torch::Tensor out = module.get_method(method)({in}).toTensor().to(torch::kFloat32).contiguous();
  const int want_r = (height - patch_px) / stride + 1, want_c = (width - patch_px) / stride + 1;
  if (out.dim() != (depth > 0 ? 4 : 3) || out.size(0) != 1 || out.size(1) != want_r || out.size(2) != want_c ||
      (depth > 0 && out.size(3) != depth)) {
    std::ostringstream os;
    os << path << ": " << method << " returned shape " << out.sizes() << ", expected [1, " << want_r << ", " << want_c
       << (depth > 0 ? ", " + std::to_string(depth) : std::string()) << "]";
    throw std::runtime_error(os.str());
  }
  rows = want_r;
  cols = want_c;
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel());
}
}  // namespace

std::vector<float> TorchCostModel::denseCost(const uint8_t* chw, int height, int width, int& rows, int& cols) const {
  return runDense(impl_->module, path_, "dense", info_.patch_px, info_.dense_stride_px, chw, height, width, rows, cols, 0);
}

std::vector<float> TorchCostModel::denseEmbed(const uint8_t* chw, int height, int width, int& rows, int& cols) const {
  return runDense(impl_->module, path_, "dense_embed", info_.patch_px, info_.dense_stride_px, chw, height, width, rows,
                  cols, info_.embedding_dim);
}

bool TorchCostModel::hasCostOfFeatures() const { return impl_->module.find_method("cost_of_features").has_value(); }

std::vector<float> TorchCostModel::costOfFeatures(const float* features, int n) const {
  if (n < 0) throw std::invalid_argument("costOfFeatures: n must be >= 0");
  if (n == 0) return {};
  if (!hasCostOfFeatures())
    throw std::logic_error(path_ + ": the model has no `cost_of_features` method (export it again with this version)");
  torch::NoGradGuard no_grad;
  const torch::Tensor in =
      torch::from_blob(const_cast<float*>(features), {n, info_.embedding_dim}, torch::kFloat32);
  const torch::Tensor out = impl_->module.get_method("cost_of_features")({in}).toTensor().to(torch::kFloat32).contiguous();
  if (out.dim() != 1 || out.size(0) != n) {
    std::ostringstream os;
    os << path_ << ": cost_of_features returned shape " << out.sizes() << ", expected [" << n << "]";
    throw std::runtime_error(os.str());
  }
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + n);
}

std::vector<float> TorchCostModel::embed(const uint8_t* chw, int batch) const {
  if (batch == 0) return {};
  torch::NoGradGuard no_grad;
  const torch::Tensor out =
      impl_->module.get_method("embed")({wrap(chw, batch, info_.patch_px)}).toTensor().to(torch::kFloat32).contiguous();
  // The load probe saw two uniform patches only; a model may answer real (textured) patches with
  // another shape, and every caller reads batch x embedding_dim floats.
  if (out.dim() != 2 || out.size(0) != batch || out.size(1) != info_.embedding_dim) {
    std::ostringstream os;
    os << path_ << ": embed returned shape " << out.sizes() << ", expected [" << batch << ", " << info_.embedding_dim
       << "]";
    throw std::runtime_error(os.str());
  }
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel());
}

}  // namespace model
}  // namespace sterling
