// model::TorchCostModel under the sanitizers: the tiny seed model of the model_reader corpus
// (make_corpus.py: mean colour -> cost, 6 features, 16 px patches) loads and evaluates, and every
// kind of bad file or metadata is a std::runtime_error naming the file.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "sterling/model/torch_cost_model.hpp"

using sterling::model::TorchCostModel;

namespace {

std::string tempPath(const std::string& name) {
  const char* tmp = std::getenv("TMPDIR");
  return std::string(tmp && *tmp ? tmp : "/tmp") + "/sterling_test_model_" + std::to_string(getpid()) + "_" + name;
}

// The seed model saved again with `metadata` as its metadata.json.
std::string withMetadata(const std::string& name, const std::string& metadata) {
  const std::string path = tempPath(name);
  torch::jit::load(STERLING_TEST_MODEL).save(path, {{"metadata.json", metadata}});
  return path;
}

void expectRefused(const std::string& path, const std::string& what) {
  try {
    TorchCostModel m(path, 1);
    ADD_FAILURE() << path << " loaded, expected a refusal about " << what;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
  std::remove(path.c_str());
}

}  // namespace

TEST(TorchCostModel, LoadsTheSeedModelAndEvaluatesBatches) {
  const TorchCostModel m(STERLING_TEST_MODEL, 1);
  EXPECT_EQ(m.info().format_version, 1);
  EXPECT_EQ(m.info().patch_px, 16);
  EXPECT_DOUBLE_EQ(m.info().patch_m, 0.5);
  EXPECT_EQ(m.info().embedding_dim, 6);
  const int px = m.info().patch_px;
  std::vector<std::uint8_t> batch(3 * 3 * px * px, 0);
  std::fill(batch.begin() + 3 * px * px, batch.end(), 255);
  const std::vector<float> c = m.cost(batch.data(), 3);
  ASSERT_EQ(c.size(), 3u);
  for (float v : c) EXPECT_TRUE(v >= 0.0f && v <= 1.0f) << v;
  EXPECT_LT(c[0], c[1]);  // darker is cheaper for this model
  EXPECT_EQ(m.embed(batch.data(), 3).size(), 3u * 6u);
  EXPECT_TRUE(m.cost(batch.data(), 0).empty());
  EXPECT_THROW(m.cost(batch.data(), -1), std::invalid_argument);
  EXPECT_EQ(m.info().dense_stride_px, 0);  // exported without a dense mode: asking for it is an error, not a crash
  int rows = 0, cols = 0;
  EXPECT_THROW(m.denseCost(batch.data(), px, px, rows, cols), std::logic_error);
}

TEST(TorchCostModel, ReadsFeatureClustersAndRefusesBadOnes) {
  const std::string ok = withMetadata("clusters.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
      "clusters": {"centers": [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]], "terrains": ["grass", "dirt"]}})");
  {
    const TorchCostModel m(ok, 1);
    EXPECT_EQ(m.info().clusters.size(), 2);
    EXPECT_EQ(m.info().clusters.names, (std::vector<std::string>{"grass", "dirt"}));
  }
  std::remove(ok.c_str());
  expectRefused(withMetadata("cdim.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                            "clusters": {"centers": [[1, 0, 0], [0, 1, 0]]}})"),
                "clusters have 3-d centres, the features are 6-d");
  expectRefused(withMetadata("crows.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                            "clusters": {"centers": [[1, 0, 0, 0, 0, 0], [0, 1]]}})"),
                "rows differ in length");
  expectRefused(withMetadata("cnames.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                             "clusters": {"centers": [[1, 0, 0, 0, 0, 0]], "terrains": ["a", "b"]}})"),
                "2 names for 1 clusters");
}

TEST(TorchCostModel, RefusesADenseModeItDoesNotHave) {
  expectRefused(withMetadata("nodense.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                               "dense_stride_px": 4})"),
                "no `dense` method");
  expectRefused(withMetadata("stride.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                              "dense_stride_px": 5})"),
                "dense_stride_px 5 does not divide patch_px 16");
  expectRefused(withMetadata("stride0.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
                                               "dense_stride_px": 1.5})"),
                "dense_stride_px must be an integer");
}

TEST(TorchCostModel, RefusesFilesThatAreNotModels) {
  expectRefused(tempPath("missing.pt"), "cannot load");
  const std::string junk = tempPath("junk.pt");
  std::ofstream(junk) << "not a zip archive";
  expectRefused(junk, "cannot load");
}

TEST(TorchCostModel, RefusesBadMetadata) {
  expectRefused(withMetadata("empty.pt", ""), "no metadata.json");
  expectRefused(withMetadata("json.pt", "{not json"), "bad metadata.json");
  expectRefused(withMetadata("version.pt", R"({"format_version": 2, "patch_px": 16, "patch_m": 0.5})"),
                "format_version 2");
  expectRefused(withMetadata("px.pt", R"({"format_version": 1, "patch_px": 4, "patch_m": 0.5})"), "patch_px 4");
  expectRefused(withMetadata("m.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": -1})"), "patch_m");
  expectRefused(withMetadata("dim.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 5})"),
                "embed returned 6 features");
}

TEST(TorchCostModel, MetadataNumbersOutOfIntRangeAreRefusedNotCast) {
  // Were undefined behaviour (UBSan): get<int>() of 1e300, and 2 * embedding_dim overflowing int.
  expectRefused(withMetadata("huge.pt", R"({"format_version": 1e300, "patch_px": 16, "patch_m": 0.5})"),
                "format_version must be an integer");
  expectRefused(withMetadata("frac.pt", R"({"format_version": 1, "patch_px": 16.5, "patch_m": 0.5})"),
                "patch_px must be an integer");
  expectRefused(withMetadata("text.pt", R"({"format_version": "1", "patch_px": 16, "patch_m": 0.5})"),
                "format_version must be an integer");
  expectRefused(
      withMetadata("dimmax.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 2147483647})"),
      "embedding_dim 2147483647 out of [1, 65536]");
  expectRefused(withMetadata("dimneg.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": -6})"),
                "embedding_dim -6");
  // 16.0 is an integer written as a float: accepted.
  const std::string ok = withMetadata("float16.pt", R"({"format_version": 1, "patch_px": 16.0, "patch_m": 0.5, "embedding_dim": 6})");
  EXPECT_EQ(TorchCostModel(ok, 1).info().patch_px, 16);
  std::remove(ok.c_str());
}
