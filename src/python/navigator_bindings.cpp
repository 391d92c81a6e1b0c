// sterling._core: the navigator (the planner nodelet's decisions) and the OccupancyGrid layout, so the
// benchmark drives the robot's own navigation code. Parameters go through the same field list as the
// nodelet's loader (core::visitNavigatorFields).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "bindings.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/image_check.hpp"
#include "sterling/core/navigator.hpp"

using namespace sterling::core;
using namespace sterling::python;

py::dict sterling::python::planToDict(const PlanResult& r) {
  py::dict d;
  d["best"] = r.best;
  d["speed"] = r.speed;
  d["yaw_rate"] = r.yaw_rate;
  const py::ssize_t n = static_cast<py::ssize_t>(r.arcs.size());
  py::array_t<double> arcs({n, static_cast<py::ssize_t>(8)});
  for (py::ssize_t i = 0; i < n; ++i) {
    const Arc& a = r.arcs[static_cast<std::size_t>(i)];
    const double row[8] = {a.curvature, a.length, a.free_length, a.clearance, a.j_geom, a.j_terrain, a.j, a.feasible ? 1.0 : 0.0};
    std::copy(row, row + 8, arcs.mutable_data(i, 0));
  }
  d["arcs"] = arcs;  // columns: curvature, length, free_length, clearance, j_geom, j_terrain, j, feasible
  return d;
}

namespace {

NavigatorParams paramsFromDict(const py::dict& d) {
  NavigatorParams p;
  std::set<std::string> known;
  visitNavigatorFields(p, [&](const char* name, auto& value) {
    using T = std::decay_t<decltype(value)>;
    known.insert(name);
    if (!d.contains(name)) return;
    const py::handle v = d[name];
    if constexpr (std::is_same_v<T, bool>) {
      if (!py::isinstance<py::bool_>(v)) throw std::invalid_argument(std::string(name) + " must be true or false");
      value = v.cast<bool>();
    } else if constexpr (std::is_same_v<T, int>) {
      // As the nodelet reads the same YAML (ros_glue::typedValue<int>): an int, or an integral float
      // (YAML "25.0") in int's range.
      const bool number = !py::isinstance<py::bool_>(v) && (py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v));
      const double x = number ? v.cast<double>() : 0.0;
      if (!number || !std::isfinite(x) || x != std::floor(x) || std::abs(x) > 2147483647.0)
        throw std::invalid_argument(std::string(name) + " must be an integer");
      value = static_cast<int>(x);
    } else {
      if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v)))
        throw std::invalid_argument(std::string(name) + " must be a number");
      value = v.cast<double>();
    }
  });
  for (const auto& kv : d) {
    const std::string key = py::str(kv.first);
    if (!known.count(key)) throw std::invalid_argument("unknown planner parameter '" + key + "'");
  }
  p.validate();
  return p;
}

py::dict paramsToDict(const NavigatorParams& p) {
  py::dict d;
  visitNavigatorFields(p, [&](const char* name, const auto& value) { d[name] = value; });
  return d;
}

py::dict reportToDict(const InputReport& r) {
  py::dict d;
  d["result"] = toString(r.result);
  d["accepted"] = r.accepted();
  d["message"] = r.message;
  return d;
}

}  // namespace

void sterling::python::bindNavigator(py::module_& m) {
  py::class_<NavigatorParams>(m, "NavigatorParams",
                              "The planner nodelet's parameters (~planner/<field>), defaults from the core.")
      .def(py::init<>())
      .def_static("from_dict", &paramsFromDict, py::arg("fields"),
                  "From a robot YAML's planner section: unknown keys, wrong types and out-of-range values raise ValueError.")
      .def("to_dict", &paramsToDict)
      .def_static("fields",
                  [] {
                    std::vector<std::string> names;
                    NavigatorParams p;
                    visitNavigatorFields(p, [&](const char* name, auto&) { names.emplace_back(name); });
                    return names;
                  })
      .def_readwrite("planner", &NavigatorParams::planner)
      .def("validate", &NavigatorParams::validate);

  py::class_<Navigator>(m, "Navigator", "The planner nodelet's decisions (core::Navigator); times in s on one clock.")
      .def(py::init<const NavigatorParams&>(), py::arg("params") = NavigatorParams{})
      .def("set_goal", [](Navigator& n, const Eigen::Vector2d& g) { return reportToDict(n.setGoal(g)); }, py::arg("goal_in_odom"))
      .def("clear_goal", &Navigator::clearGoal)
      .def_property_readonly("has_goal", &Navigator::hasGoal)
      .def(
          "odometry",
          [](Navigator& n, double stamp, const PoseTuple& pose, double speed, double now) {
            return reportToDict(n.odometry(stamp, Pose2D{pose[0], pose[1], pose[2]}, speed, now));
          },
          py::arg("stamp"), py::arg("base_in_odom"), py::arg("speed"), py::arg("now"))
      .def(
          "costmap_from_occupancy",
          [](Navigator& n, const PoseTuple& origin, bool origin_in_odom, double resolution, int width, int height,
             const py::array& values, double stamp, double now) {
            // Only int8 cells (an OccupancyGrid's own type, e.g. to_occupancy's output): a cast from
            // floats or wider integers would wrap 356 to 100 and NaN to 0 (free) without a word.
            if (!values.dtype().equal(py::dtype::of<int8_t>()))
              throw py::value_error("costmap_from_occupancy: data must be an int8 array (OccupancyGrid cells -1..100), got " +
                                    std::string(py::str(values.dtype())));
            const auto data = py::array_t<int8_t, py::array::c_style | py::array::forcecast>::ensure(values);
            return reportToDict(n.costmapFromOccupancy(Pose2D{origin[0], origin[1], origin[2]}, origin_in_odom, resolution,
                                                       width, height, data.data(), static_cast<std::size_t>(data.size()),
                                                       stamp, now));
          },
          py::arg("origin"), py::arg("origin_in_odom"), py::arg("resolution"), py::arg("width"), py::arg("height"),
          py::arg("data"), py::arg("stamp"), py::arg("now"),
          "An OccupancyGrid's cells (0..100, -1 unseen), origin in odom or in base_link at `stamp`.")
      .def(
          "obstacles_in_base",
          [](Navigator& n, double stamp, const Eigen::MatrixXd& pts, double now) {
            if (pts.size() && pts.cols() != 2) throw std::invalid_argument("obstacles must be (n, 2) base_link points");
            std::vector<Eigen::Vector2d> v;
            for (Eigen::Index i = 0; i < pts.rows() && pts.size(); ++i) v.emplace_back(pts(i, 0), pts(i, 1));
            return reportToDict(n.obstaclesInBase(stamp, v, now));
          },
          py::arg("stamp"), py::arg("points"), py::arg("now"))
      .def(
          "laser_scan",
          [](Navigator& n, double stamp, float angle_min, float angle_increment, float range_min, float range_max,
             const py::array_t<float, py::array::c_style | py::array::forcecast>& ranges, double now) {
            if (ranges.ndim() != 1) throw std::invalid_argument("laser_scan: ranges must be a 1-D array");
            const ScanPoints pts = scanToPoints({angle_min, angle_increment, range_min, range_max}, ranges.data(),
                                                static_cast<std::size_t>(ranges.size()));
            return reportToDict(n.scan(stamp, pts, now));
          },
          py::arg("stamp"), py::arg("angle_min"), py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
          py::arg("ranges"), py::arg("now"),
          "A sensor_msgs/LaserScan's ranges (float32, REP 117) from a scanner at base_link, as the nodelet takes them.")
      .def(
          "step",
          [](Navigator& n, double now) {
            NavCommand c;
            {
              py::gil_scoped_release release;
              c = n.step(now);
            }
            py::dict d;
            d["linear"] = c.linear;
            d["angular"] = c.angular;
            d["status"] = toString(c.status);
            d["goal_in_base"] = c.goal_in_base;
            if (c.planned) d["plan"] = planToDict(c.plan);
            return d;
          },
          py::arg("now"), "One control period: dict(linear, angular, status, goal_in_base[, plan]).")
      .def("reset", &Navigator::reset)
      .def("cost_at_base", &Navigator::costAtBase, py::arg("x"), py::arg("y"))
      // A copy: a reference let `nav.params.planner.max_yaw_rate = 1e6` past validate() (found by review).
      .def_property_readonly("params", [](const Navigator& n) { return n.params(); })
      .def_property_readonly("costmaps", &Navigator::costmaps)
      .def_property_readonly("obstacles", &Navigator::obstacles)
      .def_property_readonly("pose", [](const Navigator& n) {
        const Pose2D p = n.pose();
        return PoseTuple{p.x, p.y, p.theta};
      });

  m.def(
      "to_occupancy",
      [](const TerrainCostmap& map) {
        OccupancyCells o = toOccupancy(map);
        py::array_t<int8_t> data(static_cast<py::ssize_t>(o.data.size()));
        std::copy(o.data.begin(), o.data.end(), data.mutable_data());
        py::dict d;
        d["origin"] = PoseTuple{o.origin_x, o.origin_y, 0.0};
        d["resolution"] = o.resolution;
        d["width"] = o.width;
        d["height"] = o.height;
        d["data"] = data;
        return d;
      },
      py::arg("costmap"), "The costmap nodelet's OccupancyGrid cells of a costmap (origin in the BEV's frame).");

  m.def(
      "inspect_compressed_image",
      [](const py::bytes& b) {
        const std::string s = b;
        CompressedImageInfo info;
        std::string error;
        if (!inspectCompressedImage(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), info, error))
          throw std::invalid_argument(error);
        return py::make_tuple(info.format, info.width, info.height);
      },
      py::arg("data"), "(format, width, height) of a complete JPEG/PNG; ValueError naming the fault otherwise.");
  m.def("camera_encoding_channels", &cameraEncodingChannels, py::arg("encoding"),
        "Channels of a raw camera encoding the BEV nodelet and extract take; 0 for any other.");
  m.def("accepted_camera_encodings", &acceptedCameraEncodings);
  m.attr("DEFAULT_MAX_IMAGE_PIXELS") = kDefaultMaxImagePixels;
  m.def(
      "check_raw_image_layout",
      [](std::uint64_t width, std::uint64_t height, std::uint64_t step, std::uint64_t channels, std::uint64_t data_size,
         std::uint64_t max_pixels) {
        std::string error;
        return checkRawImageLayout(width, height, step, channels, data_size, max_pixels, error) ? std::string() : error;
      },
      py::arg("width"), py::arg("height"), py::arg("step"), py::arg("channels"), py::arg("data_size"),
      py::arg("max_pixels") = kDefaultMaxImagePixels, "'' when a raw image's layout is sound, else the fault.");
}
