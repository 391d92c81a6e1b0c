// sterling._core: BEV geometry, the ground-plane camera, the BEV projector, the simulator's ground
// renderer and the viewpoint buffer that cuts training patches from BEV frames.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/camera_model.hpp"
#include "sterling/core/ground_renderer.hpp"
#include "sterling/core/viewpoint_buffer.hpp"

using namespace sterling::core;
using namespace sterling::python;

namespace {

// The core's colour defaults as the binding's argument type.
std::array<int, 3> toRgbArray(const cv::Vec3b& c) { return {c[0], c[1], c[2]}; }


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

}  // namespace

void sterling::python::bindBev(py::module_& m) {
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
      "intrinsics_from_camera_info",
      [](const std::vector<double>& K, const std::vector<double>& P, const std::vector<double>& D, bool rectified) {
        if (K.size() != 9 || P.size() != 12)
          throw py::value_error("intrinsics_from_camera_info: K needs 9 values and P 12 (sensor_msgs/CameraInfo), got " +
                                std::to_string(K.size()) + " and " + std::to_string(P.size()));
        const CameraInfoIntrinsics in = intrinsicsFromCameraInfo(K.data(), P.data(), D.data(), D.size(), rectified);
        py::dict d;
        d["K"] = in.K;
        d["source"] = in.from_P ? "P" : "K";
        d["distorted"] = in.distorted;
        return d;
      },
      py::arg("K"), py::arg("P"), py::arg("D"), py::arg("rectified"),
      "The BEV nodelet's rule: dict(K = for a rectified image P's left 3 x 3 when set, else K; source 'P' or 'K';\n"
      "distorted: D non-zero).");
  m.def("is_rectified_topic", &isRectifiedTopic, py::arg("topic"),
        "True when an image topic's name says it is rectified (holds 'rect'), as the BEV nodelet decides.");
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
           py::arg("sky_zenith") = toRgbArray(RenderOptions{}.sky_zenith),
           py::arg("sky_horizon") = toRgbArray(RenderOptions{}.sky_horizon),
           py::arg("outside") = toRgbArray(RenderOptions{}.outside), py::arg("max_range") = RenderOptions{}.max_range)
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
}
