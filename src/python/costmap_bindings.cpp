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

using namespace sterling::core;
using namespace sterling::python;

void sterling::python::bindCostmap(py::module_& m) {
  py::class_<TerrainCostmap>(m, "TerrainCostmap",
                             "Terrain costs in [0, 1] over a BEV's ground region; -1 where unseen.")
      .def_readonly("rows", &TerrainCostmap::rows)
      .def_readonly("cols", &TerrainCostmap::cols)
      .def_readonly("cell_m", &TerrainCostmap::cell_m)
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
      .def(py::init([](const BevSpec& bev, int patch_px, double min_valid_fraction) {
             TilerParams p;
             p.patch_px = patch_px;
             p.min_valid_fraction = min_valid_fraction;
             p.validate();
             return CostmapTiler(bev, p);
           }),
           py::arg("bev"), py::arg("patch_px") = TilerParams{}.patch_px,
           py::arg("min_valid_fraction") = TilerParams{}.min_valid_fraction)
      .def_property_readonly("rows", &CostmapTiler::rows)
      .def_property_readonly("cols", &CostmapTiler::cols)
      .def_property_readonly("cell_m", &CostmapTiler::cellMetres)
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
          py::arg("cells"), py::arg("costs"));
}
