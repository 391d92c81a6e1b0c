// sterling._core: the costmap nodelet's logic (BEV -> model patches -> TerrainCostmap).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "bindings.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/novelty.hpp"
#include "sterling/core/preference_order.hpp"

using namespace sterling::core;
using namespace sterling::python;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

FeatureClusters clustersFromArray(const FloatArray& centers, const std::vector<std::string>& names = {}) {
  if (centers.ndim() != 2) throw std::invalid_argument("centers must be [k, D]");
  FeatureClusters c;
  c.dim = static_cast<int>(centers.shape(1));
  c.centers.assign(centers.data(), centers.data() + centers.size());
  c.names = names;
  c.validate();
  return c;
}

// features [N, dim]; returns N.
int featureRows(const FloatArray& features, int dim, const char* what) {
  if (features.ndim() != 2 || features.shape(1) != dim)
    throw std::invalid_argument(std::string(what) + ": features must be [N, " + std::to_string(dim) + "]");
  if (features.shape(0) > std::numeric_limits<int>::max())
    throw std::invalid_argument(std::string(what) + ": more than 2^31 - 1 features");
  return static_cast<int>(features.shape(0));
}

NoveltyBank bankFromArray(const FloatArray& bank, int k, float threshold) {
  if (bank.ndim() != 2) throw std::invalid_argument("bank must be [N, D]");
  NoveltyBank b;
  b.dim = static_cast<int>(bank.shape(1));
  b.bank.assign(bank.data(), bank.data() + bank.size());
  b.k = k;
  b.threshold = threshold;
  b.validate(threshold != 0.0f);
  return b;
}

template <typename T>
py::array_t<T> toArray(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

}  // namespace

void sterling::python::bindCostmap(py::module_& m) {
  py::class_<TerrainCostmap>(m, "TerrainCostmap",
                             "Terrain costs in [0, 1] over a BEV's ground region; -1 where unseen.")
      .def_readonly("rows", &TerrainCostmap::rows)
      .def_readonly("cols", &TerrainCostmap::cols)
      .def_readonly("cell_m", &TerrainCostmap::cell_m)
      .def_readonly("window_m", &TerrainCostmap::window_m)
      .def_readonly("offset_m", &TerrainCostmap::offset_m)
      .def_readonly("bev", &TerrainCostmap::bev)
      .def_property_readonly("cost",
                             [](const TerrainCostmap& c) {
                               py::array_t<float> a({c.rows, c.cols});
                               std::copy(c.cost.begin(), c.cost.end(), a.mutable_data());
                               return a;
                             })
      .def_property_readonly("novel",
                             [](const TerrainCostmap& c) {
                               py::array_t<bool> a({c.rows, c.cols});
                               for (std::size_t i = 0; i < c.cost.size(); ++i) a.mutable_data()[i] = !c.novel.empty() && c.novel[i];
                               return a;
                             },
                             "[rows, cols] True where the terrain is novel (all False when novelty is not scored).")
      .def("at", &TerrainCostmap::at, py::arg("x"), py::arg("y"), "Cost at a base_link point; -1 when unseen.")
      .def("cell_centre",
           [](const TerrainCostmap& c, int row, int col) {
             double x, y;
             c.cellCentre(row, col, x, y);
             return py::make_tuple(x, y);
           },
           py::arg("row"), py::arg("col"));

  py::class_<CostmapTiler>(m, "CostmapTiler", "Cuts a BEV into the model's patches; assembles their costs.")
      .def(py::init([](const BevSpec& bev, int patch_px, double min_valid_fraction, int stride_px) {
             TilerParams p{patch_px, min_valid_fraction, stride_px};
             p.validate();
             return CostmapTiler(bev, p);
           }),
           py::arg("bev"), py::arg("patch_px") = TilerParams{}.patch_px,
           py::arg("min_valid_fraction") = TilerParams{}.min_valid_fraction, py::arg("stride_px") = TilerParams{}.stride_px)
      .def_property_readonly("rows", &CostmapTiler::rows)
      .def_property_readonly("cols", &CostmapTiler::cols)
      .def_property_readonly("cell_m", &CostmapTiler::cellMetres)
      .def_property_readonly("offset_m", &CostmapTiler::offsetMetres)
      .def_property_readonly("stride_px", [](const CostmapTiler& t) { return t.params().stride(); })
      .def_property_readonly("dense", [](const CostmapTiler& t) { return t.params().dense(); })
      .def(
          "tile",
          [](const CostmapTiler& t, const py::array& bev, const py::array& valid, bool bgr) {
            const MatView img = matFromArray(bev, "bev"), mask = matFromArray(valid, "valid");
            TileBatch b;
            {
              py::gil_scoped_release release;
              b = t.tile(img.mat, mask.mat, bgr);
            }
            const py::ssize_t n = b.count();
            const py::ssize_t px = n ? static_cast<py::ssize_t>(std::lround(std::sqrt(b.chw.size() / (3.0 * n)))) : 0;
            py::array_t<uint8_t> chw({n, static_cast<py::ssize_t>(3), px, px});
            std::copy(b.chw.begin(), b.chw.end(), chw.mutable_data());
            py::array_t<int32_t> cells(n);
            std::copy(b.cells.begin(), b.cells.end(), cells.mutable_data());
            return py::make_tuple(chw, cells);
          },
          py::arg("bev"), py::arg("valid"), py::arg("bgr") = true,
          "Returns (patches uint8 RGB [N, 3, px, px], cell indices [N]) of the cells seen well enough.")
      .def(
          "assemble",
          [](const CostmapTiler& t, const std::vector<int>& cells, const std::vector<float>& costs) {
            TileBatch b;
            b.cells = cells;
            return t.assemble(b, costs);
          },
          py::arg("cells"), py::arg("costs"))
      .def(
          "whole_image",
          [](const CostmapTiler& t, const py::array& bev, bool bgr) {
            const MatView img = matFromArray(bev, "bev");
            const std::vector<uint8_t> chw = t.wholeImage(img.mat, bgr);
            py::array_t<uint8_t> out({static_cast<py::ssize_t>(1), static_cast<py::ssize_t>(3),
                                      static_cast<py::ssize_t>(img.mat.rows), static_cast<py::ssize_t>(img.mat.cols)});
            std::copy(chw.begin(), chw.end(), out.mutable_data());
            return out;
          },
          py::arg("bev"), py::arg("bgr") = true, "The whole BEV as uint8 RGB [1, 3, H, W], the model's dense() input.")
      .def(
          "assemble_dense",
          [](const CostmapTiler& t, const py::array_t<float, py::array::c_style | py::array::forcecast>& dense,
             int model_stride_px, const py::array& valid) {
            if (dense.ndim() != 2) throw std::invalid_argument("assemble_dense: dense costs must be [rows, cols]");
            const MatView mask = matFromArray(valid, "valid");
            const std::vector<float> v(dense.data(), dense.data() + dense.size());
            return t.assembleDense(v, static_cast<int>(dense.shape(0)), static_cast<int>(dense.shape(1)), model_stride_px,
                                   mask.mat);
          },
          py::arg("dense"), py::arg("model_stride_px"), py::arg("valid"),
          "The costmap of the model's dense() output [rows, cols] (squares below min_valid_fraction seen: -1).");

  py::class_<PreferenceOrder>(m, "PreferenceOrder",
                              "An operator ranking of a model's feature clusters, applied at runtime (no retraining).")
      .def(py::init([](const std::string& order, const FloatArray& centers, const std::vector<std::string>& names) {
             return PreferenceOrder::parse(order, clustersFromArray(centers, names));
           }),
           py::arg("order"), py::arg("centers"), py::arg("names") = std::vector<std::string>{},
           "Parses 'a>b=c' (cluster ids, or names of `names`); ValueError naming the problem.")
      .def_property_readonly("tiers", &PreferenceOrder::tiers)
      .def_property_readonly("tier_of_cluster", &PreferenceOrder::tierOfCluster)
      .def_property_readonly("cluster_costs", &PreferenceOrder::clusterCosts)
      .def("canonical", &PreferenceOrder::canonical);

  m.def(
      "costs_by_cluster",
      [](const FloatArray& features, const FloatArray& centers, const std::vector<float>& cluster_costs) {
        const FeatureClusters c = clustersFromArray(centers);
        return toArray(costsByCluster(features.data(), featureRows(features, c.dim, "costs_by_cluster"), c, cluster_costs));
      },
      py::arg("features"), py::arg("centers"), py::arg("cluster_costs"),
      "The cost of each feature's nearest cluster centre, as the costmap nodelet computes it at runtime.");

  m.def(
      "tiler_stride_for",
      [](int requested_stride_px, int patch_px, int model_dense_stride_px) {
        std::string why;
        TilerParams want;
        want.patch_px = patch_px;
        want.stride_px = requested_stride_px;
        const TilerParams p = tilerParamsFor(want, model_dense_stride_px, why);  // a stride not dividing the patch: why
        p.validate();
        return py::make_tuple(p.stride_px, why);
      },
      py::arg("requested_stride_px"), py::arg("patch_px"), py::arg("model_dense_stride_px"),
      "(stride_px the costmap uses, why the request was not honoured or '') as the costmap nodelet decides.");

  m.def(
      "bev_matches_model_resolution",
      [](double bev_px_per_m, double model_px_per_m) {
        std::string why;
        return bevMatchesModelResolution(bev_px_per_m, model_px_per_m, why) ? std::string() : why;
      },
      py::arg("bev_px_per_m"), py::arg("model_px_per_m"),
      "'' when the costmap nodelet costs a BEV of this resolution with the model, else why it refuses it.");

  py::class_<TilerParams>(m, "TilerParams", "The costmap's tiling defaults (~costmap/min_valid_fraction, stride_px).")
      .def(py::init<>())
      .def_readonly("patch_px", &TilerParams::patch_px)
      .def_readonly("min_valid_fraction", &TilerParams::min_valid_fraction)
      .def_readonly("stride_px", &TilerParams::stride_px);

  py::class_<NoveltyParams>(m, "NoveltyParams", "What a costmap does with novel terrain (~costmap/novelty, novel_cost).")
      .def(py::init([](bool enabled, double novel_cost) {
             NoveltyParams p{enabled, novel_cost};
             p.validate();
             return p;
           }),
           py::arg("enabled") = NoveltyParams{}.enabled, py::arg("novel_cost") = NoveltyParams{}.novel_cost)
      .def_readonly("enabled", &NoveltyParams::enabled)
      .def_readonly("novel_cost", &NoveltyParams::novel_cost);

  py::class_<NoveltyDetector>(m, "NoveltyDetector",
                              "Novel terrain: a feature whose k-th nearest training feature is farther than the "
                              "calibrated threshold (as the costmap nodelet scores it).")
      .def(py::init([](const FloatArray& bank, int k, float threshold) {
             return NoveltyDetector(bankFromArray(bank, k, threshold));
           }),
           py::arg("bank"), py::arg("k"), py::arg("threshold"))
      .def_property_readonly("threshold", [](const NoveltyDetector& d) { return d.bank().threshold; })
      .def(
          "scores",
          [](const NoveltyDetector& d, const FloatArray& features) {
            return toArray(d.scores(features.data(), featureRows(features, d.bank().dim, "scores")));
          },
          py::arg("features"), "k-th neighbour distance over the threshold, per feature [N] (> 1: novel).")
      .def(
          "apply",
          [](const NoveltyDetector& d, const FloatArray& features, const std::vector<float>& costs, float novel_cost) {
            std::vector<float> c = costs;
            const std::vector<uint8_t> flags =
                d.apply(features.data(), featureRows(features, d.bank().dim, "apply"), novel_cost, c);
            py::array_t<bool> f(static_cast<py::ssize_t>(flags.size()));
            std::copy(flags.begin(), flags.end(), f.mutable_data());
            return py::make_tuple(toArray(c), f);
          },
          py::arg("features"), py::arg("costs"), py::arg("novel_cost"),
          "(costs with novel_cost where the feature is novel and the cost seen, novel flags [N]).");

  m.def(
      "mark_invalid_costs_unseen",
      [](std::vector<float> costs) {
        const int invalid = markInvalidCostsUnseen(costs);
        return py::make_tuple(toArray(costs), invalid);
      },
      py::arg("costs"), "(costs with the non-finite or out-of-[0, 1] ones -1, how many), as the costmap nodelet does.");

  m.def(
      "calibrate_novelty_threshold",
      [](const FloatArray& bank, int k, const FloatArray& held_out, double quantile) {
        const NoveltyBank b = bankFromArray(bank, k, 0.0f);
        return calibrateNoveltyThreshold(b, held_out.data(), featureRows(held_out, b.dim, "calibrate_novelty_threshold"),
                                         quantile);
      },
      py::arg("bank"), py::arg("k"), py::arg("held_out"), py::arg("quantile"),
      "The novelty threshold: the quantile of the held-out features' k-th neighbour distances in the bank.");
}
