// sterling._core: the IPT spectra (periodogram, SpectralWindow), as the IPT nodelet and the offline
// extraction compute them.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "sterling/core/ipt_channels.hpp"
#include "sterling/core/spectral_window.hpp"

using namespace sterling::core;
using namespace sterling::python;

namespace {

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

void sterling::python::bindIpt(py::module_& m) {
  m.def("periodogram", &periodogramPy, py::arg("x"), py::arg("fs"),
        "One-sided PSD equal to scipy.signal.periodogram(x, fs, axis=0) with default arguments.\n"
        "x: (n,) or (n, c); returns (freqs (n//2+1,), psd (n//2+1,) or (n//2+1, c)).");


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
             const py::array_t<double, py::array::c_style | py::array::forcecast>& values) {
            // c_style: a strided or reversed view is copied, not read as if packed.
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

  py::class_<SpectralWindowParams>(m, "SpectralWindowParams",
                                   "The IPT window's defaults (robot YAML ipt/window, max_latency, max_gap_periods, "
                                   "max_future; history is the core's).")
      .def(py::init<>())
      .def_readonly("window", &SpectralWindowParams::window)
      .def_readonly("max_latency", &SpectralWindowParams::max_latency)
      .def_readonly("max_gap_periods", &SpectralWindowParams::max_gap_periods)
      .def_readonly("history", &SpectralWindowParams::history)
      .def_readonly("max_future", &SpectralWindowParams::max_future);

  // The IPT channels (ipt_channels.hpp): extract packs a bag's messages with these, the IPT nodelet
  // with the same functions through the message types.
  m.attr("IMU_CHANNELS") = kImuChannels;
  m.attr("LEG_JOINT_COUNT") = kLegJoints;
  m.attr("LEG_CHANNELS") = kLegChannels;
  m.attr("FOOT_CHANNELS") = kFootChannels;
  m.attr("FOOT_NAMES") = std::vector<std::string>(kFootNames, kFootNames + kFeet);
  m.def("default_leg_joints", &defaultLegJoints, "Spot's leg joints in channel order: ipt/joints' default.");
  m.def("check_leg_joints", &checkLegJoints, py::arg("joints"),
        "'' when the list can be ipt/joints (12 distinct non-empty names), else the fault.");
  m.def("ipt_channels", &iptChannels, py::arg("stream"), "Channels of an IPT stream (imu, legs, feet); 0 if unknown.");
  m.def("imu_channels", &imuChannels, py::arg("angular_velocity"), py::arg("linear_acceleration"),
        "The IMU stream's channels (angular velocity x, y, linear acceleration z) of one sample.");
  m.def(
      "pack_joints",
      [](const std::vector<std::string>& names, const std::vector<double>& position,
         const std::vector<double>& velocity, const std::vector<double>& effort,
         const std::vector<std::string>& joints) {
        std::vector<double> channels;
        std::string why;
        const JointPacking r = packJoints(names, position, velocity, effort, joints, channels, why);
        return py::make_tuple(toString(r), r == JointPacking::kOk ? py::cast(channels) : py::none(), why);
      },
      py::arg("names"), py::arg("position"), py::arg("velocity"), py::arg("effort"), py::arg("joints"),
      "(status, values, why) of a JointState's arrays for the legs stream: status ok (values: positions,\n"
      "velocities, efforts of `joints`), size_mismatch, missing_joint or other_publisher (none of `joints`:\n"
      "an arm's message on the same topic, skipped); values is None and why says the fault unless ok.");
  m.def(
      "pack_feet",
      [](const std::vector<std::string>& names, const std::vector<std::array<double, 3>>& position,
         const std::vector<double>& mean, const std::vector<double>& std) {
        std::vector<double> channels;
        std::string why;
        const bool ok = packFeet(names, position, mean, std, channels, why);
        return py::make_tuple(ok ? py::cast(channels) : py::none(), why);
      },
      py::arg("names"), py::arg("position"), py::arg("penetration_mean"), py::arg("penetration_std"),
      "(values, why) of a FootStates' arrays for the feet stream (position: (x, y, z) per foot); values is\n"
      "None and why says the fault when the message is refused.");
}
