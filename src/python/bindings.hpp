// What the binding files of sterling._core share: one bind function per area, which core_module.cpp
// calls in order (pybind11 writes a signature when a function is defined; a class it names that is
// not registered yet appears as its C++ name, so e.g. BevSpec must come before the costmap's
// classes), the (x, y, theta) pose tuple and the numpy <-> cv::Mat copies.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <opencv2/core.hpp>
#include <array>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sterling/core/arc_planner.hpp"
#include "sterling/core/se2.hpp"

namespace py = pybind11;

namespace sterling {
namespace python {

void bindIpt(py::module_& m);        // ipt_bindings.cpp: periodogram, SpectralWindow, the IPT channels
void bindBev(py::module_& m);        // bev_bindings.cpp: BEV geometry, camera, projector, renderer, viewpoints
void bindCostmap(py::module_& m);    // costmap_bindings.cpp: TerrainCostmap, CostmapTiler
void bindPlanner(py::module_& m);    // planner_bindings.cpp: wrap_angle, CostGrid, TerrainHistory, ArcPlanner
void bindNavigator(py::module_& m);  // navigator_bindings.cpp: Navigator, OccupancyGrid cells, image check

/// A plan as the Python side sees it (ArcPlanner.plan and Navigator.step share it).
py::dict planToDict(const core::PlanResult& r);  // navigator_bindings.cpp

using PoseTuple = std::array<double, 3>;
inline core::Pose2D toPose(const PoseTuple& p) { return core::Pose2D{p[0], p[1], p[2]}; }
inline PoseTuple fromPose(const core::Pose2D& p) { return {p.x, p.y, p.theta}; }

/// A cv::Mat header over a C-contiguous numpy array; `keep` owns the memory.
struct MatView {
  py::array keep;
  cv::Mat mat;
};

inline MatView matFromArray(const py::array& input, const std::string& what) {
  if (input.ndim() != 2 && input.ndim() != 3)
    throw std::invalid_argument(what + " must have shape (H, W) or (H, W, C), got " +
                                std::to_string(input.ndim()) + " dimensions");
  // equal(), not is(): the same type with metadata is another dtype object; a byte-swapped one is
  // not equal and is refused.
  int depth;
  if (input.dtype().equal(py::dtype::of<uint8_t>())) depth = CV_8U;
  else if (input.dtype().equal(py::dtype::of<uint16_t>())) depth = CV_16U;
  else if (input.dtype().equal(py::dtype::of<float>())) depth = CV_32F;
  else
    throw std::invalid_argument(what + " must be uint8, uint16 or float32, got " +
                                std::string(py::str(input.dtype())));
  for (py::ssize_t d = 0; d < input.ndim(); ++d)  // cv::Mat sizes are int: a larger one would wrap
    if (input.shape(d) > std::numeric_limits<int>::max())
      throw std::invalid_argument(what + " is too large (" + std::to_string(input.shape(d)) + " along axis " +
                                  std::to_string(d) + ")");
  MatView v;
  v.keep = py::array::ensure(input, py::array::c_style);
  const int rows = static_cast<int>(v.keep.shape(0)), cols = static_cast<int>(v.keep.shape(1));
  const int ch = v.keep.ndim() == 3 ? static_cast<int>(v.keep.shape(2)) : 1;
  if (ch < 1 || ch > 4) throw std::invalid_argument(what + " must have 1 to 4 channels");
  if (rows == 0 || cols == 0) return v;  // empty Mat: the core reports it
  v.mat = cv::Mat(rows, cols, CV_MAKETYPE(depth, ch), const_cast<void*>(v.keep.data()));
  return v;
}

inline py::array arrayFromMat(const cv::Mat& m, bool keep_channel_axis) {
  py::dtype dt;
  switch (m.depth()) {
    case CV_8U: dt = py::dtype::of<uint8_t>(); break;
    case CV_16U: dt = py::dtype::of<uint16_t>(); break;
    case CV_32F: dt = py::dtype::of<float>(); break;
    case CV_64F: dt = py::dtype::of<double>(); break;
    default: throw std::runtime_error("internal: unexpected cv::Mat depth");
  }
  std::vector<py::ssize_t> shape{m.rows, m.cols};
  if (m.channels() > 1 || keep_channel_axis) shape.push_back(m.channels());
  py::array out(dt, shape);
  const std::size_t row_bytes = m.cols * m.elemSize();
  auto* dst = static_cast<uint8_t*>(out.mutable_data());
  for (int r = 0; r < m.rows; ++r) std::memcpy(dst + r * row_bytes, m.ptr(r), row_bytes);
  return out;
}

}  // namespace python
}  // namespace sterling
