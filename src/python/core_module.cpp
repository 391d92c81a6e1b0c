// sterling._core: Python bindings of the ROS-free featurization core (the same library the
// nodelets link). Arrays in and out are numpy; errors raise ValueError (std::invalid_argument)
// or IndexError (std::out_of_range) with the core's message.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sterling/core/bev_projector.hpp"
#include "sterling/core/arc_planner.hpp"
#include "sterling/core/camera_model.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/ground_renderer.hpp"
#include "sterling/core/se2.hpp"
#include "sterling/core/spectral_window.hpp"
#include "sterling/core/terrain_history.hpp"
#include "sterling/core/viewpoint_buffer.hpp"

namespace py = pybind11;
using namespace sterling::core;

void bindNavigator(py::module& m);  // navigator_bindings.cpp
py::dict planToDict(const PlanResult& r);  // navigator_bindings.cpp

namespace {

using PoseTuple = std::array<double, 3>;
Pose2D toPose(const PoseTuple& p) { return Pose2D{p[0], p[1], p[2]}; }
PoseTuple fromPose(const Pose2D& p) { return {p.x, p.y, p.theta}; }

/// A cv::Mat header over a C-contiguous numpy array; `keep` owns the memory.
struct MatView {
  py::array keep;
  cv::Mat mat;
};

MatView matFromArray(const py::array& input, const std::string& what) {
  if (input.ndim() != 2 && input.ndim() != 3)
    throw std::invalid_argument(what + " must have shape (H, W) or (H, W, C), got " +
                                std::to_string(input.ndim()) + " dimensions");
  int depth;
  if (input.dtype().is(py::dtype::of<uint8_t>())) depth = CV_8U;
  else if (input.dtype().is(py::dtype::of<uint16_t>())) depth = CV_16U;
  else if (input.dtype().is(py::dtype::of<float>())) depth = CV_32F;
  else
    throw std::invalid_argument(what + " must be uint8, uint16 or float32, got " +
                                std::string(py::str(input.dtype())));
  MatView v;
  v.keep = py::array::ensure(input, py::array::c_style);
  const int rows = static_cast<int>(v.keep.shape(0)), cols = static_cast<int>(v.keep.shape(1));
  const int ch = v.keep.ndim() == 3 ? static_cast<int>(v.keep.shape(2)) : 1;
  if (ch < 1 || ch > 4) throw std::invalid_argument(what + " must have 1 to 4 channels");
  if (rows == 0 || cols == 0) return v;  // empty Mat: the core reports it
  v.mat = cv::Mat(rows, cols, CV_MAKETYPE(depth, ch), const_cast<void*>(v.keep.data()));
  return v;
}

py::array arrayFromMat(const cv::Mat& m, bool keep_channel_axis) {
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

Eigen::MatrixXd toMatrix(const py::array_t<double, py::array::forcecast>& x, const char* what) {
  if (x.ndim() == 1) {
    Eigen::MatrixXd m(x.shape(0), 1);
    auto r = x.unchecked<1>();
    for (py::ssize_t i = 0; i < x.shape(0); ++i) m(i, 0) = r(i);
    return m;
  }
  if (x.ndim() == 2) {
    Eigen::MatrixXd m(x.shape(0), x.shape(1));
    auto r = x.unchecked<2>();
    for (py::ssize_t i = 0; i < x.shape(0); ++i)
      for (py::ssize_t j = 0; j < x.shape(1); ++j) m(i, j) = r(i, j);
    return m;
  }
  throw std::invalid_argument(std::string(what) + " must have shape (n,) or (n, c), got " +
                              std::to_string(x.ndim()) + " dimensions");
}

py::tuple periodogramPy(const py::array_t<double, py::array::forcecast>& x, double fs) {
  const Spectrum s = periodogram(toMatrix(x, "x"), fs);
  if (x.ndim() == 1) return py::make_tuple(s.freqs, Eigen::VectorXd(s.psd.col(0)));
  return py::make_tuple(s.freqs, s.psd);
}

Eigen::Matrix3d checkedMatrix3(const Eigen::MatrixXd& m, const char* what) {
  if (m.rows() != 3 || m.cols() != 3)
    throw std::invalid_argument(std::string(what) + " must be 3x3, got " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()));
  return m;
}

Eigen::Matrix4d checkedMatrix4(const Eigen::MatrixXd& m, const char* what) {
  if (m.rows() != 4 || m.cols() != 4)
    throw std::invalid_argument(std::string(what) + " must be 4x4, got " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()));
  return m;
}

const char* addResultName(ViewpointBuffer::AddResult r) {
  switch (r) {
    case ViewpointBuffer::AddResult::kAdded: return "added";
    case ViewpointBuffer::AddResult::kTooClose: return "too_close";
    case ViewpointBuffer::AddResult::kResetTimeJump: return "reset_time_jump";
  }
  return "unknown";
}

const char* pushResultName(SpectralWindow::PushResult r) {
  switch (r) {
    case SpectralWindow::PushResult::kAccepted: return "accepted";
    case SpectralWindow::PushResult::kReplaced: return "replaced";
    case SpectralWindow::PushResult::kTooOld: return "too_old";
    case SpectralWindow::PushResult::kRejected: return "rejected";
  }
  return "unknown";
}

int resolveStream(const SpectralWindow& w, const py::object& stream) {
  if (py::isinstance<py::str>(stream)) {
    const std::string name = stream.cast<std::string>();
    const int i = w.streamIndex(name);
    if (i < 0) throw std::out_of_range("SpectralWindow: no stream named '" + name + "'");
    return i;
  }
  return stream.cast<int>();
}

py::dict windowToDict(const StreamWindow& w, const StreamSpec& spec) {
  py::dict d;
  d["stream"] = spec.name;
  d["status"] = toString(w.status);
  d["message"] = w.message;
  d["end_stamp"] = w.end_stamp;
  if (w.status == WindowStatus::kOk) {
    d["samples"] = w.samples;
    d["freqs"] = w.spectrum.freqs;
    d["psd"] = w.spectrum.psd;
  } else {
    d["samples"] = py::none();
    d["freqs"] = py::none();
    d["psd"] = py::none();
  }
  return d;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "sterling's ROS-free featurization core (BEV homography, viewpoint patches, IPT spectra)";

  m.def("periodogram", &periodogramPy, py::arg("x"), py::arg("fs"),
        "One-sided PSD equal to scipy.signal.periodogram(x, fs, axis=0) with default arguments.\n"
        "x: (n,) or (n, c); returns (freqs (n//2+1,), psd (n//2+1,) or (n//2+1, c)).");

  m.def("wrap_angle", &wrapAngle, py::arg("angle"));

  py::class_<BevSpec>(m, "BevSpec", "Ground region and scale of a BEV image (px/m, m).")
      .def(py::init([](double resolution, double x_min, double x_max, double half_width) {
             BevSpec s{resolution, x_min, x_max, half_width};
             s.validate();
             return s;
           }),
           py::arg("resolution") = BevSpec{}.resolution, py::arg("x_min") = BevSpec{}.x_min,
           py::arg("x_max") = BevSpec{}.x_max, py::arg("half_width") = BevSpec{}.half_width)
      .def_readonly("resolution", &BevSpec::resolution)
      .def_readonly("x_min", &BevSpec::x_min)
      .def_readonly("x_max", &BevSpec::x_max)
      .def_readonly("half_width", &BevSpec::half_width)
      .def_property_readonly("width", &BevSpec::width)
      .def_property_readonly("height", &BevSpec::height)
      .def("bev_to_ground", &BevSpec::bevToGround)
      .def("ground_to_bev", &BevSpec::groundToBev)
      .def("__repr__", [](const BevSpec& s) {
        return "BevSpec(resolution=" + std::to_string(s.resolution) + ", x_min=" + std::to_string(s.x_min) +
               ", x_max=" + std::to_string(s.x_max) + ", half_width=" + std::to_string(s.half_width) + ")";
      });

  py::class_<GroundPlaneCamera>(m, "GroundPlaneCamera",
                                "Pinhole camera above the ground plane z = 0 of base_link.")
      .def(py::init([](const Eigen::MatrixXd& K, const Eigen::MatrixXd& T, int width, int height) {
             return GroundPlaneCamera(checkedMatrix3(K, "K"), checkedMatrix4(T, "T_base_camera"), width, height);
           }),
           py::arg("K"), py::arg("T_base_camera"), py::arg("width") = 0, py::arg("height") = 0)
      .def_property_readonly("K", &GroundPlaneCamera::K)
      .def_property_readonly("T_base_camera", &GroundPlaneCamera::baseFromCamera)
      .def_property_readonly("width", &GroundPlaneCamera::width)
      .def_property_readonly("height", &GroundPlaneCamera::height)
      .def_property_readonly("height_above_ground", &GroundPlaneCamera::height_above_ground)
      .def_property_readonly("ground_to_pixel", &GroundPlaneCamera::groundToPixel)
      .def_property_readonly("pixel_to_ground", &GroundPlaneCamera::pixelToGround)
      .def("project", &GroundPlaneCamera::project, py::arg("p_base"),
           "Pixel (u, v) of a base_link point, or None when it is not in front of the camera.")
      .def("ground_point_of_pixel", &GroundPlaneCamera::groundPointOfPixel, py::arg("u"), py::arg("v"),
           "Ground point (x, y) in base_link seen at pixel (u, v), or None for sky.");

  m.def(
      "bev_homography",
      [](const Eigen::MatrixXd& K, const Eigen::MatrixXd& T, double resolution, double x_min, double x_max,
         double half_width) {
        const GroundPlaneCamera cam(checkedMatrix3(K, "K"), checkedMatrix4(T, "T_base_camera"));
        return bevHomography(cam, BevSpec{resolution, x_min, x_max, half_width});
      },
      py::arg("K"), py::arg("T_base_camera"), py::arg("resolution"), py::arg("x_min"), py::arg("x_max"),
      py::arg("half_width"),
      "3x3 homography mapping camera pixels (u, v, 1) to BEV pixels (column, row, 1), where\n"
      "column = (half_width - y) * resolution and row = (x_max - x) * resolution.");

  py::class_<BevProjector>(m, "BevProjector", "Warps camera images into the BEV (one remap per frame).")
      .def(py::init<const GroundPlaneCamera&, const BevSpec&>(), py::arg("camera"), py::arg("spec"))
      .def(
          "warp",
          [](const BevProjector& p, const py::array& image) {
            const MatView v = matFromArray(image, "image");
            BevImage b;
            {
              py::gil_scoped_release release;
              b = p.warp(v.mat);
            }
            return py::make_tuple(arrayFromMat(b.image, image.ndim() == 3), arrayFromMat(b.valid, false));
          },
          py::arg("image"), "Returns (bev image, validity mask uint8 0/255).")
      .def_property_readonly("homography", &BevProjector::homography)
      .def_property_readonly("valid_mask", [](const BevProjector& p) { return arrayFromMat(p.validMask(), false); })
      .def_property_readonly("visible_fraction", &BevProjector::visibleFraction)
      .def_property_readonly("spec", &BevProjector::spec)
      .def_property_readonly("camera", &BevProjector::camera);

  py::class_<GroundTexture>(m, "GroundTexture",
                            "Top-down ground image: column = (x - x_min) * resolution, row = (y_max - y) * resolution.")
      .def(py::init([](const py::array& image, double resolution, double x_min, double y_max) {
             const MatView v = matFromArray(image, "texture image");
             GroundTexture t{v.mat.clone(), resolution, x_min, y_max};
             t.validate();
             return t;
           }),
           py::arg("image"), py::arg("resolution"), py::arg("x_min"), py::arg("y_max"))
      .def_readonly("resolution", &GroundTexture::resolution)
      .def_readonly("x_min", &GroundTexture::x_min)
      .def_readonly("y_max", &GroundTexture::y_max)
      .def_property_readonly("shape", [](const GroundTexture& t) { return py::make_tuple(t.image.rows, t.image.cols); });

  py::class_<GroundRenderer>(m, "GroundRenderer", "Renders a camera image of a textured ground plane.")
      .def(py::init([](std::array<int, 3> zenith, std::array<int, 3> horizon, std::array<int, 3> outside,
                       double max_range) {
             auto vec = [](const std::array<int, 3>& c) {
               return cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                                cv::saturate_cast<uint8_t>(c[2]));
             };
             return GroundRenderer(RenderOptions{vec(zenith), vec(horizon), vec(outside), max_range});
           }),
           py::arg("sky_zenith") = std::array<int, 3>{235, 200, 150},
           py::arg("sky_horizon") = std::array<int, 3>{250, 235, 220},
           py::arg("outside") = std::array<int, 3>{90, 90, 90}, py::arg("max_range") = RenderOptions{}.max_range)
      .def(
          "render",
          [](const GroundRenderer& r, const GroundPlaneCamera& cam, const GroundTexture& tex, const PoseTuple& pose) {
            cv::Mat img;
            {
              py::gil_scoped_release release;
              img = r.render(cam, tex, toPose(pose));
            }
            return arrayFromMat(img, true);
          },
          py::arg("camera"), py::arg("texture"), py::arg("world_from_base"),
          "Camera image (H, W, 3) uint8 seen from the robot pose (x, y, theta) in the texture's frame.")
      .def(
          "ground_mask",
          [](const GroundRenderer& r, const GroundPlaneCamera& cam) { return arrayFromMat(r.groundMask(cam), false); },
          py::arg("camera"));

  py::class_<ViewpointBuffer>(m, "ViewpointBuffer",
                              "Recent BEV frames with their odometry poses; patches of the ground under a pose.")
      .def(py::init([](const BevSpec& bev, double min_travel, int max_frames, double max_distance, int patch_px,
                       double patch_m, double min_valid_fraction) {
             return ViewpointBuffer(bev, ViewpointBufferParams{min_travel, max_frames, max_distance},
                                    PatchSpec{patch_px, patch_m, min_valid_fraction});
           }),
           py::arg("bev_spec"), py::arg("min_travel") = ViewpointBufferParams{}.min_travel,
           py::arg("max_frames") = ViewpointBufferParams{}.max_frames,
           py::arg("max_distance") = ViewpointBufferParams{}.max_distance,
           py::arg("patch_px") = PatchSpec{}.side_px, py::arg("patch_m") = PatchSpec{}.side_m,
           py::arg("min_valid_fraction") = PatchSpec{}.min_valid_fraction)
      .def(
          "add",
          [](ViewpointBuffer& b, double stamp, const PoseTuple& pose, const py::array& bev, const py::array& valid) {
            const MatView img = matFromArray(bev, "bev");
            const MatView mask = matFromArray(valid, "valid");
            return addResultName(b.add(stamp, toPose(pose), img.mat.clone(), mask.mat.clone()));
          },
          py::arg("stamp"), py::arg("pose"), py::arg("bev"), py::arg("valid"),
          "Offers a BEV frame taken at pose (x, y, theta); returns 'added', 'too_close' or 'reset_time_jump'.")
      .def(
          "patches_at",
          [](const ViewpointBuffer& b, const PoseTuple& pose) {
            std::vector<Patch> ps;
            {
              py::gil_scoped_release release;
              ps = b.patchesAt(toPose(pose));
            }
            const PatchSpec& spec = b.patchSpec();
            const int ch = b.frames().empty() ? 3 : b.frames().front().image.channels();
            py::array_t<uint8_t> images({static_cast<py::ssize_t>(ps.size()), static_cast<py::ssize_t>(spec.side_px),
                                         static_cast<py::ssize_t>(spec.side_px), static_cast<py::ssize_t>(ch)});
            py::array_t<double> frac(static_cast<py::ssize_t>(ps.size()));
            py::array_t<double> stamps(static_cast<py::ssize_t>(ps.size()));
            py::array_t<double> dist(static_cast<py::ssize_t>(ps.size()));
            py::array_t<double> poses({static_cast<py::ssize_t>(ps.size()), static_cast<py::ssize_t>(3)});
            const std::size_t bytes = static_cast<std::size_t>(spec.side_px) * spec.side_px * ch;
            for (std::size_t i = 0; i < ps.size(); ++i) {
              if (ps[i].image.depth() != CV_8U || !ps[i].image.isContinuous())
                throw std::invalid_argument("ViewpointBuffer.patches_at returns uint8 patches; add uint8 BEV frames");
              std::memcpy(images.mutable_data(i), ps[i].image.data, bytes);
              frac.mutable_at(i) = ps[i].valid_fraction;
              stamps.mutable_at(i) = ps[i].source_stamp;
              dist.mutable_at(i) = ps[i].distance;
              poses.mutable_at(i, 0) = ps[i].source_pose.x;
              poses.mutable_at(i, 1) = ps[i].source_pose.y;
              poses.mutable_at(i, 2) = ps[i].source_pose.theta;
            }
            py::dict d;
            d["patches"] = images;
            d["valid_fraction"] = frac;
            d["source_stamp"] = stamps;
            d["source_pose"] = poses;
            d["distance"] = dist;
            return d;
          },
          py::arg("pose"),
          "Patches of the ground square under pose (x, y, theta), newest source frame first: a dict of\n"
          "patches (k, px, px, C) uint8, valid_fraction (k,), source_stamp (k,), source_pose (k, 3), distance (k,).")
      .def("patch_to_frame_bev",
           [](const ViewpointBuffer& b, const PoseTuple& frame_pose, const PoseTuple& query) {
             return b.patchToFrameBev(toPose(frame_pose), toPose(query));
           },
           py::arg("frame_pose"), py::arg("query"))
      .def("__len__", &ViewpointBuffer::size)
      .def("clear", &ViewpointBuffer::clear)
      .def_property_readonly("frame_stamps",
                             [](const ViewpointBuffer& b) {
                               std::vector<double> s;
                               for (const auto& f : b.frames()) s.push_back(f.stamp);
                               return s;
                             })
      .def_property_readonly("frame_poses", [](const ViewpointBuffer& b) {
        std::vector<PoseTuple> s;
        for (const auto& f : b.frames()) s.push_back(fromPose(f.pose));
        return s;
      });

  py::class_<SpectralWindow>(m, "SpectralWindow",
                             "Per-stream sample buffers -> fixed-length windows and their one-sided PSD.")
      .def(py::init([](const std::vector<py::dict>& streams, double window, double max_latency,
                       double max_gap_periods, double history) {
             std::vector<StreamSpec> specs;
             for (const py::dict& d : streams) {
               for (const char* key : {"name", "rate", "channels"})
                 if (!d.contains(key))
                   throw std::invalid_argument(std::string("SpectralWindow: a stream dict lacks '") + key + "'");
               StreamSpec s;
               s.name = d["name"].cast<std::string>();
               s.rate = d["rate"].cast<double>();
               s.channels = d["channels"].cast<int>();
               s.bins = d.contains("bins") ? d["bins"].cast<int>() : 0;
               specs.push_back(s);
             }
             return SpectralWindow(specs, SpectralWindowParams{window, max_latency, max_gap_periods, history});
           }),
           py::arg("streams"), py::arg("window") = SpectralWindowParams{}.window,
           py::arg("max_latency") = SpectralWindowParams{}.max_latency,
           py::arg("max_gap_periods") = SpectralWindowParams{}.max_gap_periods,
           py::arg("history") = SpectralWindowParams{}.history,
           "streams: list of dicts {name, rate (Hz), channels, bins (optional, 0 = all)}.")
      .def(
          "push",
          [](SpectralWindow& w, const py::object& stream, double stamp,
             const py::array_t<double, py::array::forcecast>& values) {
            const int i = resolveStream(w, stream);
            if (values.ndim() != 1) return pushResultName(SpectralWindow::PushResult::kRejected);
            return pushResultName(w.push(i, stamp, values.data(), static_cast<std::size_t>(values.shape(0))));
          },
          py::arg("stream"), py::arg("stamp"), py::arg("values"),
          "Adds one sample; returns 'accepted', 'replaced', 'too_old' or 'rejected'.")
      .def(
          "push_many",
          [](SpectralWindow& w, const py::object& stream, const py::array_t<double, py::array::forcecast>& stamps,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& values) {
            const int i = resolveStream(w, stream);
            if (stamps.ndim() != 1 || values.ndim() != 2 || values.shape(0) != stamps.shape(0))
              throw std::invalid_argument("push_many: stamps must be (m,) and values (m, channels)");
            std::size_t accepted = 0;
            for (py::ssize_t k = 0; k < stamps.shape(0); ++k) {
              const auto r = w.push(i, stamps.at(k), values.data(k, 0), static_cast<std::size_t>(values.shape(1)));
              accepted += (r == SpectralWindow::PushResult::kAccepted || r == SpectralWindow::PushResult::kReplaced);
            }
            return accepted;
          },
          py::arg("stream"), py::arg("stamps"), py::arg("values"),
          "Adds m samples in order; returns how many were accepted.")
      .def(
          "window",
          [](const SpectralWindow& w, const py::object& stream, double t) {
            const int i = resolveStream(w, stream);
            return windowToDict(w.window(i, t), w.streams()[static_cast<std::size_t>(i)]);
          },
          py::arg("stream"), py::arg("t"),
          "dict(stream, status, message, end_stamp, samples (n, c), freqs, psd (bins, c)); arrays are None\n"
          "unless status == 'ok'.")
      .def(
          "windows",
          [](const SpectralWindow& w, double t) {
            py::dict out;
            const auto ws = w.windows(t);
            for (std::size_t i = 0; i < ws.size(); ++i)
              out[py::str(w.streams()[i].name)] = windowToDict(ws[i], w.streams()[i]);
            return out;
          },
          py::arg("t"))
      .def("window_length", [](const SpectralWindow& w, const py::object& s) { return w.windowLength(resolveStream(w, s)); })
      .def("bin_count", [](const SpectralWindow& w, const py::object& s) { return w.binCount(resolveStream(w, s)); })
      .def("buffered_samples",
           [](const SpectralWindow& w, const py::object& s) { return w.bufferedSamples(resolveStream(w, s)); })
      .def("dropped_samples",
           [](const SpectralWindow& w, const py::object& s) { return w.droppedSamples(resolveStream(w, s)); })
      .def_property_readonly("stream_names",
                             [](const SpectralWindow& w) {
                               std::vector<std::string> n;
                               for (const auto& s : w.streams()) n.push_back(s.name);
                               return n;
                             })
      .def("clear", &SpectralWindow::clear);

  // --- costmap tiling and the arc planner (the costmap and planner nodelets' logic) -------------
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

  py::class_<CostGrid>(m, "CostGrid", "A cost grid in the odometry frame (OccupancyGrid layout).")
      .def_static(
          "from_costmap",
          [](const TerrainCostmap& map, const PoseTuple& base_in_odom, double stamp) {
            return CostGrid::fromCostmap(map, toPose(base_in_odom), stamp);
          },
          py::arg("costmap"), py::arg("base_in_odom"), py::arg("stamp"))
      .def("at", &CostGrid::at, py::arg("x"), py::arg("y"))
      .def_readonly("stamp", &CostGrid::stamp)
      .def_readonly("width", &CostGrid::width)
      .def_readonly("height", &CostGrid::height)
      .def_readonly("resolution", &CostGrid::resolution);

  py::class_<TerrainHistory>(m, "TerrainHistory", "The planner's memory of recent cost grids (newest seen wins).")
      .def(py::init([](double max_age, int max_grids) { return TerrainHistory(TerrainHistoryParams{max_age, max_grids}); }),
           py::arg("max_age") = TerrainHistoryParams{}.max_age, py::arg("max_grids") = TerrainHistoryParams{}.max_grids)
      .def("add", &TerrainHistory::add, py::arg("grid"))
      .def("at", &TerrainHistory::at, py::arg("x"), py::arg("y"))
      .def("__len__", &TerrainHistory::size)
      .def("clear", &TerrainHistory::clear)
      .def_property_readonly("newest_stamp", &TerrainHistory::newestStamp);

  py::class_<ArcPlannerParams>(m, "ArcPlannerParams", "Parameters of the arc planner (defaults from the core).")
      .def(py::init<>())
#define STERLING_FIELD(f) .def_readwrite(#f, &ArcPlannerParams::f)
      STERLING_FIELD(num_arcs) STERLING_FIELD(max_curvature) STERLING_FIELD(max_free_path_length)
      STERLING_FIELD(robot_length) STERLING_FIELD(robot_width) STERLING_FIELD(obstacle_margin)
      STERLING_FIELD(max_clearance) STERLING_FIELD(clearance_fraction) STERLING_FIELD(collision_step)
      STERLING_FIELD(alpha) STERLING_FIELD(distance_weight) STERLING_FIELD(free_path_weight)
      STERLING_FIELD(clearance_weight) STERLING_FIELD(terrain_weight) STERLING_FIELD(gamma)
      STERLING_FIELD(terrain_samples) STERLING_FIELD(terrain_spacing) STERLING_FIELD(footprint_step) STERLING_FIELD(unseen_cost) STERLING_FIELD(max_speed)
      STERLING_FIELD(max_accel) STERLING_FIELD(max_decel) STERLING_FIELD(dt) STERLING_FIELD(latency)
      STERLING_FIELD(max_yaw_rate)
#undef STERLING_FIELD
      .def("validate", &ArcPlannerParams::validate);

  py::class_<ArcPlanner>(m, "ArcPlanner", "graph_navigation-style constant-curvature arc planner (Eq. 2 terrain term).")
      .def(py::init([](const ArcPlannerParams& p) {
             p.validate();
             return ArcPlanner(p);
           }),
           py::arg("params") = ArcPlannerParams{})
      .def_property_readonly("params", &ArcPlanner::params)
      .def(
          "plan",
          [](const ArcPlanner& planner, const Eigen::Vector2d& goal, const Eigen::MatrixXd& obstacles,
             const TerrainHistory* history, const PoseTuple& base_in_odom, double speed) {
            if (obstacles.size() && obstacles.cols() != 2)
              throw std::invalid_argument("plan: obstacles must be (n, 2) base_link points");
            std::vector<Eigen::Vector2d> obs;
            for (Eigen::Index i = 0; i < obstacles.rows() && obstacles.size(); ++i) obs.emplace_back(obstacles(i, 0), obstacles(i, 1));
            TerrainQuery terrain;
            const Pose2D T = toPose(base_in_odom);
            // Same lookup as the planner nodelet: current base_link -> odom -> the newest grid that saw it.
            if (history) terrain = [history, T](double x, double y) {
              const Pose2D q = T.compose(Pose2D{x, y, 0.0});
              return history->at(q.x, q.y);
            };
            PlanResult r;
            {
              py::gil_scoped_release release;
              r = planner.plan(goal, obs, terrain, speed);
            }
            return planToDict(r);
          },
          py::arg("goal"), py::arg("obstacles"), py::arg("history") = nullptr,
          py::arg("base_in_odom") = PoseTuple{0.0, 0.0, 0.0}, py::arg("speed") = 0.0,
          "Plans towards goal (base_link). history: a TerrainHistory or None (terrain ignored);\n"
          "base_in_odom: the current base_link pose in the history's (odometry) frame.\n"
          "Returns dict(best, speed, yaw_rate, arcs (n, 8): curvature, length, free_length, clearance,\n"
          "j_geom, j_terrain, j, feasible).");
  bindNavigator(m);
}
