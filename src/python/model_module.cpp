// sterling._model: the costmap nodelet's model step (model::TorchCostModel, model::Costmapper) for
// Python, so that the benchmark and the hike cost each camera frame with the robot's own class
// instead of a Python copy of it. A module of its own because it links libtorch: sterling._core
// (extract, the planner, the tests) stays free of it. Debian's python3-torch and libtorch-dev are
// the same libtorch (libtorch_cpu.so.1.13), so importing torch beside it loads one copy.
//
// The core's types it takes and returns (BevSpec, NoveltyParams, TerrainCostmap, CostmapTiler) are
// registered by sterling._core, which this module imports first; pybind11 shares registered types
// between modules of one build.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>

#include "bindings.hpp"
#include "sterling/model/costmapper.hpp"
#include "sterling/model/torch_cost_model.hpp"

using namespace sterling;
using sterling::python::MatView;
using sterling::python::matFromArray;

PYBIND11_MODULE(_model, m) {
  m.doc() = "the costmap nodelet's TorchScript cost model and per-frame costmap step (libtorch)";
  py::module_::import("sterling._core");  // BevSpec, TilerParams, NoveltyParams, TerrainCostmap, CostmapTiler

  py::class_<model::TorchCostModel>(m, "CostModel",
                                    "An exported cost model loaded and contract-checked by the costmap nodelet's loader.")
      .def(py::init([](const std::string& path, int threads) {
             // The nodelet's construction: glibc malloc tuned and OpenBLAS's pool held to one thread
             // (process-wide, as in the nodelet manager), `threads` intra-op threads.
             py::gil_scoped_release release;
             return std::make_unique<model::TorchCostModel>(path, threads);
           }),
           py::arg("path"), py::arg("threads") = 1,
           "Loads `path`; RuntimeError naming the file and the fault when the loader refuses it.")
      .def_property_readonly("path", &model::TorchCostModel::path)
      .def_property_readonly("patch_px", [](const model::TorchCostModel& c) { return c.info().patch_px; })
      .def_property_readonly("patch_m", [](const model::TorchCostModel& c) { return c.info().patch_m; })
      .def_property_readonly("px_per_m", [](const model::TorchCostModel& c) { return c.info().px_per_m; })
      .def_property_readonly("embedding_dim", [](const model::TorchCostModel& c) { return c.info().embedding_dim; })
      .def_property_readonly("dense_stride_px", [](const model::TorchCostModel& c) { return c.info().dense_stride_px; })
      .def_property_readonly("method", [](const model::TorchCostModel& c) { return c.info().method; })
      .def_property_readonly("preference_order", [](const model::TorchCostModel& c) { return c.info().preference_order; })
      .def_property_readonly("clusters", [](const model::TorchCostModel& c) { return c.info().clusters.size(); },
                             "How many feature clusters it carries (0: it cannot be re-ranked at runtime).")
      .def_property_readonly("novelty_bank", [](const model::TorchCostModel& c) { return c.info().novelty.size(); },
                             "How many training features its novelty bank holds (0: it does not score novelty).")
      .def_property_readonly("metadata_json", [](const model::TorchCostModel& c) { return c.info().metadata_json; });

  m.def(
      "parse_order",
      [](const model::TorchCostModel& cost_model, const std::string& order) {
        return model::Costmapper::parseOrder(cost_model, order)->canonical();
      },
      py::arg("model"), py::arg("order"),
      "The order as the costmap nodelet checks a ~set_preference_order request (canonical form); ValueError "
      "when the model carries no clusters or the order does not rank each of them once.");

  py::class_<model::CostmapFrame>(m, "CostmapFrame", "One camera frame's costmap and its counts.")
      .def_readonly("map", &model::CostmapFrame::map)
      .def_readonly("evaluated", &model::CostmapFrame::evaluated, "costs the model returned")
      .def_readonly("invalid", &model::CostmapFrame::invalid, "of those, not finite or outside [0, 1]: unseen")
      .def_readonly("novel", &model::CostmapFrame::novel, "cells of the map costed as novel terrain");

  py::class_<model::Costmapper>(m, "Costmapper", "The costmap nodelet's per-frame step: BEV -> TerrainCostmap.")
      .def(py::init([](const model::TorchCostModel& cost_model, const core::BevSpec& bev, double min_valid_fraction,
                       int stride_px, const core::NoveltyParams& novelty) {
             core::TilerParams requested;  // patch_px: the model's
             requested.min_valid_fraction = min_valid_fraction;
             requested.stride_px = stride_px;
             return std::make_unique<model::Costmapper>(cost_model, bev, requested, novelty);
           }),
           py::arg("model"), py::arg("bev"), py::arg("min_valid_fraction") = core::TilerParams{}.min_valid_fraction,
           py::arg("stride_px") = core::TilerParams{}.stride_px, py::arg("novelty") = core::NoveltyParams{},
           py::keep_alive<1, 2>(),  // it holds a reference to the model
           "As the nodelet builds it from ~costmap/min_valid_fraction, stride_px, novelty and novel_cost; "
           "ValueError for a BEV that does not split into the model's patches.")
      .def_property_readonly("tiler", &model::Costmapper::tiler, py::return_value_policy::reference_internal)
      .def_property_readonly("stride_refusal", &model::Costmapper::strideRefusal,
                             "Why the requested stride is not used ('' when it is).")
      .def_property_readonly("scores_novelty", &model::Costmapper::scoresNovelty)
      .def_property_readonly("novelty_refusal", &model::Costmapper::noveltyRefusal,
                             "Why novelty was asked for and is not scored ('' otherwise).")
      .def("set_preference_order", &model::Costmapper::setPreferenceOrder, py::arg("order"),
           "Costs from another ranking of the model's clusters from the next frame on ('' = the model's own); "
           "ValueError, nothing changed, if the order does not rank each cluster once.")
      .def("apply_order_or_own_costs", &model::Costmapper::applyOrderOrOwnCosts, py::arg("order"),
           "A configured order (the robot YAML's costmap.preference_order) applied as the costmap nodelet "
           "applies it: one the model refuses leaves the model's own costs. Returns why it was refused ('' if applied).")
      .def_property_readonly("preference_order",
                             [](const model::Costmapper& c) {
                               return c.preferenceOrder() ? c.preferenceOrder()->canonical() : std::string();
                             })
      .def(
          "compute",
          [](const model::Costmapper& c, const py::array& bev, const py::array& valid, bool bgr) {
            const MatView img = matFromArray(bev, "bev"), mask = matFromArray(valid, "valid");
            // The GIL stays held: set_preference_order replaces the order compute() reads, and the
            // nodelet serialises the two with its model mutex; here the GIL does that.
            return c.compute(img.mat, mask.mat, bgr);
          },
          py::arg("bev"), py::arg("valid"), py::arg("bgr") = true,
          "The CostmapFrame of one BEV (uint8 [H, W, 3]; `bgr` False for RGB) and its validity mask (uint8 [H, W]).");
}
