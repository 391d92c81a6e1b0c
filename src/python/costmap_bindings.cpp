// sterling._core: the costmap nodelet's logic (BEV -> model patches -> TerrainCostmap).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "bindings.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/preference_order.hpp"

using namespace sterling::core;
using namespace sterling::python;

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
      .def(py::init([](const std::string& order, const py::array_t<float, py::array::c_style | py::array::forcecast>& centers,
                       const std::vector<std::string>& names) {
             if (centers.ndim() != 2) throw std::invalid_argument("centers must be [k, D]");
             FeatureClusters c;
             c.dim = static_cast<int>(centers.shape(1));
             c.centers.assign(centers.data(), centers.data() + centers.size());
             c.names = names;
             return PreferenceOrder::parse(order, c);
           }),
           py::arg("order"), py::arg("centers"), py::arg("names") = std::vector<std::string>{},
           "Parses 'a>b=c' (cluster ids, or names of `names`); ValueError naming the problem.")
      .def_property_readonly("tiers", &PreferenceOrder::tiers)
      .def_property_readonly("tier_of_cluster", &PreferenceOrder::tierOfCluster)
      .def_property_readonly("cluster_costs", &PreferenceOrder::clusterCosts)
      .def("canonical", &PreferenceOrder::canonical);

  m.def(
      "costs_by_cluster",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& features,
         const py::array_t<float, py::array::c_style | py::array::forcecast>& centers, const std::vector<float>& cluster_costs) {
        if (features.ndim() != 2 || centers.ndim() != 2 || features.shape(1) != centers.shape(1))
          throw std::invalid_argument("costs_by_cluster: features [N, D] and centers [k, D] of the same D");
        FeatureClusters c;
        c.dim = static_cast<int>(centers.shape(1));
        c.centers.assign(centers.data(), centers.data() + centers.size());
        c.validate();
        const std::vector<float> out = costsByCluster(features.data(), static_cast<int>(features.shape(0)), c, cluster_costs);
        py::array_t<float> a(static_cast<py::ssize_t>(out.size()));
        std::copy(out.begin(), out.end(), a.mutable_data());
        return a;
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
        want.validate();
        const TilerParams p = tilerParamsFor(want, model_dense_stride_px, why);
        return py::make_tuple(p.stride_px, why);
      },
      py::arg("requested_stride_px"), py::arg("patch_px"), py::arg("model_dense_stride_px"),
      "(stride_px the costmap uses, why the request was not honoured or '') as the costmap nodelet decides.");
}
