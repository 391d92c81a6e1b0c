// model::TorchCostModel under the sanitizers: the tiny seed model of the model_reader corpus
// (make_corpus.py: mean colour -> cost, 6 features, 16 px patches) loads and evaluates, and every
// kind of bad file or metadata is a std::runtime_error naming the file.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "sterling/model/costmapper.hpp"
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
                "embed returned shape [2, 6], expected [2, 5]");
}

TEST(TorchCostModel, AnEmbedOfTheWrongShapeOnRealPatchesIsAnErrorNotAnOverread) {
  // Passes the load probe (two uniform patches) and answers textured patches, which real BEV cells
  // are, with one row of features whatever the batch: callers read batch x D floats from it.
  torch::jit::Module module("ShiftyEmbed");
  module.define(R"(
    def forward(self, x):
        return x.float().mean(dim=[1, 2, 3]) / 255.0
    def embed(self, x):
        spread = x.float().flatten(1).std(dim=1)
        if bool(spread.max() < 1e-6):
            return torch.zeros([x.size(0), 6])
        return torch.zeros([1, 6])
  )");
  const std::string path = tempPath("shifty_embed.pt");
  module.save(path, {{"metadata.json", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6})"}});
  const TorchCostModel m(path, 1);
  const int px = m.info().patch_px;
  std::vector<std::uint8_t> batch(3 * 3 * px * px);
  for (std::size_t i = 0; i < batch.size(); ++i) batch[i] = static_cast<std::uint8_t>((i * 37) % 251);
  try {
    m.embed(batch.data(), 3);
    ADD_FAILURE() << "a [1, 6] embedding of 3 patches was accepted";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
    EXPECT_NE(msg.find("embed returned shape [1, 6], expected [3, 6]"), std::string::npos) << msg;
  }
  std::remove(path.c_str());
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
  // px_per_m is checked against every BEV: inf (patch_m 5e-324) fitted any, a negative one none.
  expectRefused(withMetadata("ppm_inf.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 5e-324, "embedding_dim": 6})"),
                "px_per_m inf out of (0, 10000] px/m");
  expectRefused(
      withMetadata("ppm_neg.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "px_per_m": -128, "embedding_dim": 6})"),
      "px_per_m -128.000000 out of (0, 10000] px/m");
  expectRefused(
      withMetadata("ppm_off.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "px_per_m": 64, "embedding_dim": 6})"),
      "px_per_m 64.000000 disagrees with patch_px / patch_m = 32.000000 px/m");
  // 16.0 is an integer written as a float: accepted.
  const std::string ok = withMetadata("float16.pt", R"({"format_version": 1, "patch_px": 16.0, "patch_m": 0.5, "embedding_dim": 6})");
  EXPECT_EQ(TorchCostModel(ok, 1).info().patch_px, 16);
  std::remove(ok.c_str());
}

// The novelty contract: the corpus's novelty_model.pt (make_corpus.py) has a bank of grey patches'
// features, so a grey BEV half is known and a saturated red half novel.
namespace {
std::string noveltyModelPath() {
  std::string p = STERLING_TEST_MODEL;
  return p.substr(0, p.rfind('/') + 1) + "novelty_model.pt";
}

// A 2 m x 2 m BEV at 32 px/m (4 x 4 cells of the model's 16 px patches): the left half (y > 0)
// grey, the right half red, all seen.
const sterling::core::BevSpec kSmallBev{32.0, 0.0, 2.0, 1.0};  // resolution, x_min, x_max, half_width
}  // namespace

TEST(Costmapper, ScoresNovelTerrainWhenAskedAndTheModelCarriesABank) {
  using sterling::model::Costmapper;
  const TorchCostModel m(noveltyModelPath(), 1);
  ASSERT_EQ(m.info().novelty.size(), 21);
  EXPECT_EQ(m.info().novelty.k, 2);
  const auto& bev = kSmallBev;
  cv::Mat img(bev.height(), bev.width(), CV_8UC3, cv::Scalar(80, 80, 80)), valid(img.size(), CV_8UC1, cv::Scalar(255));
  img(cv::Rect(img.cols / 2, 0, img.cols / 2, img.rows)).setTo(cv::Scalar(0, 0, 230));  // BGR red on the right
  sterling::core::NoveltyParams on;
  on.enabled = true;
  on.novel_cost = 0.95;
  const Costmapper with(m, bev, sterling::core::TilerParams{16, 0.5, 0}, on);
  ASSERT_TRUE(with.scoresNovelty()) << with.noveltyRefusal();
  const auto frame = with.compute(img, valid, true);
  ASSERT_EQ(frame.map.novel.size(), frame.map.cost.size());
  EXPECT_EQ(frame.novel, 8);  // the red half: 4 rows x 2 columns
  for (int r = 0; r < frame.map.rows; ++r)
    for (int c = 0; c < frame.map.cols; ++c) {
      double x, y;
      frame.map.cellCentre(r, c, x, y);
      EXPECT_EQ(frame.map.isNovel(r, c), y < 0) << r << "," << c;
      if (y < 0) EXPECT_FLOAT_EQ(frame.map.cost[r * frame.map.cols + c], 0.95f);
    }
  // Off (the default): the same frame is costed by the model's head alone, nothing novel, and the
  // costs of the known half agree with the novelty path's (one encoder pass gives the same costs).
  const Costmapper without(m, bev, sterling::core::TilerParams{16, 0.5, 0});
  EXPECT_FALSE(without.scoresNovelty());
  EXPECT_TRUE(without.noveltyRefusal().empty());
  const auto plain = without.compute(img, valid, true);
  EXPECT_EQ(plain.novel, 0);
  EXPECT_TRUE(plain.map.novel.empty());
  for (std::size_t i = 0; i < plain.map.cost.size(); ++i)
    if (!frame.map.novel[i]) EXPECT_NEAR(plain.map.cost[i], frame.map.cost[i], 1e-5f);
  // A model without a bank: asked for novelty, it says why not, and costs as before.
  const TorchCostModel old(STERLING_TEST_MODEL, 1);
  const Costmapper none(old, bev, sterling::core::TilerParams{16, 0.5, 0}, on);
  EXPECT_FALSE(none.scoresNovelty());
  EXPECT_NE(none.noveltyRefusal().find("carries no novelty bank"), std::string::npos) << none.noveltyRefusal();
  EXPECT_EQ(none.compute(img, valid, true).novel, 0);
}

TEST(Costmapper, AConfiguredOrderTheModelRefusesLeavesItsOwnCostsNotAnEarlierOrder) {
  using sterling::model::Costmapper;
  const std::string path = withMetadata("ordered.pt", R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6,
      "clusters": {"centers": [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]], "terrains": ["grass", "dirt"]}})");
  {
    const TorchCostModel m(path, 1);
    Costmapper c(m, kSmallBev, sterling::core::TilerParams{16, 0.5, 0});
    EXPECT_EQ(c.applyOrderOrOwnCosts("dirt>grass"), "");
    ASSERT_NE(c.preferenceOrder(), nullptr);
    EXPECT_EQ(c.preferenceOrder()->canonical(), "1>0");
    // A reload keeps the order in force; this model refuses it: its own costs, and the reason.
    const std::string why = c.applyOrderOrOwnCosts("0>0");
    EXPECT_NE(why.find("ranked twice"), std::string::npos) << why;
    EXPECT_EQ(c.preferenceOrder(), nullptr);
    EXPECT_EQ(c.applyOrderOrOwnCosts(""), "");
    EXPECT_EQ(c.preferenceOrder(), nullptr);
    // setPreferenceOrder keeps the earlier order on a refusal (the service's rule: a typo changes nothing).
    c.setPreferenceOrder("grass=dirt");
    EXPECT_THROW(c.setPreferenceOrder("1>2"), std::invalid_argument);
    ASSERT_NE(c.preferenceOrder(), nullptr);
    EXPECT_EQ(c.preferenceOrder()->canonical(), "0=1");
  }
  std::remove(path.c_str());
}

TEST(TorchCostModel, RefusesNoveltyItCannotScore) {
  const std::string base = R"({"format_version": 1, "patch_px": 16, "patch_m": 0.5, "embedding_dim": 6, )";
  // metadata claiming novelty on the plain seed model: no bank method
  expectRefused(withMetadata("nobank.pt", base + R"("novelty": {"k": 2, "threshold": 0.05}})"),
                "no `cost_of_features` / `novelty_bank_features` method");
  // the novelty model with a k larger than its bank, or no threshold
  const auto resave = [](const std::string& name, const std::string& meta) {
    const std::string path = tempPath(name);
    torch::jit::load(noveltyModelPath()).save(path, {{"metadata.json", meta}});
    return path;
  };
  expectRefused(resave("bigk.pt", base + R"("novelty": {"k": 50, "threshold": 0.05}})"), "fewer than k = 50");
  expectRefused(resave("noth.pt", base + R"("novelty": {"k": 2, "threshold": 0}})"), "threshold must be a positive");
  expectRefused(resave("kfrac.pt", base + R"("novelty": {"k": 2.5, "threshold": 0.05}})"), "novelty.k must be an integer");
}
