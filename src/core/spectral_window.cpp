#include "sterling/core/spectral_window.hpp"

#include <opencv2/core.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

// Grid times this close to a received stamp use that sample as is (stamps are ns-rounded).
constexpr double kSnap = 1e-6;  // s

}  // namespace

Spectrum periodogram(const Eigen::MatrixXd& x, double fs) {
  if (x.rows() < 1 || x.cols() < 1) fail("periodogram: the input is empty");
  if (!std::isfinite(fs) || fs <= 0.0) fail("periodogram: fs must be finite and > 0 Hz");
  if (!x.allFinite()) fail("periodogram: the input contains NaN or infinity");
  const int n = static_cast<int>(x.rows()), c = static_cast<int>(x.cols());
  const int bins = n / 2 + 1;

  // Eigen is column-major: channel j is contiguous, i.e. a c x n row-major matrix for OpenCV.
  Eigen::MatrixXd centred = x.rowwise() - x.colwise().mean();  // scipy's detrend='constant'
  cv::Mat rows(c, n, CV_64F, centred.data());
  cv::Mat spectrum;
  cv::dft(rows, spectrum, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);

  Spectrum out;
  out.freqs.resize(bins);
  for (int k = 0; k < bins; ++k) out.freqs(k) = k * fs / n;
  out.psd.resize(bins, c);
  const double scale = 1.0 / (fs * n);  // boxcar: sum(w^2) = n
  for (int j = 0; j < c; ++j) {
    const cv::Vec2d* row = spectrum.ptr<cv::Vec2d>(j);
    for (int k = 0; k < bins; ++k) {
      double p = (row[k][0] * row[k][0] + row[k][1] * row[k][1]) * scale;
      // One-sided: fold negative frequencies, except DC and (even n) Nyquist.
      if (k > 0 && !(n % 2 == 0 && k == n / 2)) p *= 2.0;
      out.psd(k, j) = p;
    }
  }
  return out;
}

const char* toString(WindowStatus status) {
  switch (status) {
    case WindowStatus::kOk: return "ok";
    case WindowStatus::kNoData: return "no_data";
    case WindowStatus::kNotEnoughHistory: return "not_enough_history";
    case WindowStatus::kStale: return "stale";
    case WindowStatus::kGap: return "gap";
    case WindowStatus::kNotFinite: return "not_finite";
  }
  return "unknown";
}

void SpectralWindowParams::validate() const {
  if (!std::isfinite(window) || window <= 0.0) fail("SpectralWindowParams.window must be finite and > 0 s");
  if (!std::isfinite(max_latency) || max_latency < 0.0)
    fail("SpectralWindowParams.max_latency must be finite and >= 0 s");
  if (!std::isfinite(max_gap_periods) || max_gap_periods < 1.0)
    fail("SpectralWindowParams.max_gap_periods must be finite and >= 1");
  if (!std::isfinite(history) || history < 0.0) fail("SpectralWindowParams.history must be finite and >= 0 s");
  if (!std::isfinite(max_future) || max_future < 0.0) fail("SpectralWindowParams.max_future must be finite and >= 0 s");
}

SpectralWindow::SpectralWindow(std::vector<StreamSpec> streams, const SpectralWindowParams& params)
    : streams_(std::move(streams)), params_(params) {
  params_.validate();
  if (streams_.empty()) fail("SpectralWindow needs at least one stream");
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    const StreamSpec& s = streams_[i];
    if (s.name.empty()) fail("SpectralWindow: stream " + std::to_string(i) + " has no name");
    for (std::size_t j = 0; j < i; ++j)
      if (streams_[j].name == s.name) fail("SpectralWindow: duplicate stream name '" + s.name + "'");
    if (!std::isfinite(s.rate) || s.rate <= 0.0) fail("SpectralWindow: stream '" + s.name + "' needs rate > 0 Hz");
    if (s.channels < 1) fail("SpectralWindow: stream '" + s.name + "' needs channels >= 1");
    const long n = std::lround(params_.window * s.rate);
    if (n < 2 || n > (1L << 22)) {
      std::ostringstream os;
      os << "SpectralWindow: stream '" << s.name << "' would hold " << n
         << " samples per window; window * rate must give 2 to 4194304 samples";
      fail(os.str());
    }
    if (s.bins < 0 || s.bins > n / 2 + 1) {
      std::ostringstream os;
      os << "SpectralWindow: stream '" << s.name << "' asks for " << s.bins << " bins; a window of " << n
         << " samples has " << n / 2 + 1 << " (0 = all)";
      fail(os.str());
    }
  }
  buffers_.resize(streams_.size());
}

const StreamSpec& SpectralWindow::spec(int stream) const {
  if (stream < 0 || stream >= static_cast<int>(streams_.size()))
    throw std::out_of_range("SpectralWindow: no stream with index " + std::to_string(stream));
  return streams_[static_cast<std::size_t>(stream)];
}

int SpectralWindow::streamIndex(const std::string& name) const {
  for (std::size_t i = 0; i < streams_.size(); ++i)
    if (streams_[i].name == name) return static_cast<int>(i);
  return -1;
}

int SpectralWindow::windowLength(int stream) const {
  return static_cast<int>(std::lround(params_.window * spec(stream).rate));
}

int SpectralWindow::binCount(int stream) const {
  const StreamSpec& s = spec(stream);
  return s.bins > 0 ? s.bins : windowLength(stream) / 2 + 1;
}

std::size_t SpectralWindow::bufferedSamples(int stream) const {
  spec(stream);
  return buffers_[static_cast<std::size_t>(stream)].samples.size();
}

std::size_t SpectralWindow::droppedSamples(int stream) const {
  spec(stream);
  return buffers_[static_cast<std::size_t>(stream)].dropped;
}

void SpectralWindow::clear() {
  for (Buffer& b : buffers_) b = Buffer{};
}

SpectralWindow::PushResult SpectralWindow::push(int stream, double stamp, const double* values, std::size_t count,
                                                double now) {
  spec(stream);  // throws for an unknown stream
  cleared_ = false;
  if (!std::isfinite(now)) {
    ++buffers_[static_cast<std::size_t>(stream)].dropped;
    return PushResult::kRejected;
  }
  for (const Buffer& b : buffers_)
    if (!b.samples.empty() && b.samples.back().stamp > now + params_.max_future) {
      clear();
      cleared_ = true;
      break;
    }
  if (std::isfinite(stamp) && stamp > now + params_.max_future) {
    ++buffers_[static_cast<std::size_t>(stream)].dropped;
    return PushResult::kFuture;
  }
  return push(stream, stamp, values, count);
}

SpectralWindow::PushResult SpectralWindow::push(int stream, double stamp, const double* values,
                                                std::size_t count) {
  const StreamSpec& s = spec(stream);
  Buffer& b = buffers_[static_cast<std::size_t>(stream)];
  if (!std::isfinite(stamp) || values == nullptr || count != static_cast<std::size_t>(s.channels)) {
    ++b.dropped;
    return PushResult::kRejected;
  }
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(values[i]) || std::abs(values[i]) > kMaxAbsValue) {
      ++b.dropped;
      return PushResult::kRejected;
    }
  Sample sample{stamp, Eigen::Map<const Eigen::VectorXd>(values, static_cast<Eigen::Index>(count))};
  const double horizon = params_.window + params_.max_latency + params_.history;

  PushResult result = PushResult::kAccepted;
  if (b.samples.empty() || stamp > b.samples.back().stamp) {
    b.samples.push_back(std::move(sample));
  } else {
    if (stamp < b.samples.back().stamp - horizon) {
      ++b.dropped;
      return PushResult::kTooOld;
    }
    auto it = std::lower_bound(b.samples.begin(), b.samples.end(), stamp,
                               [](const Sample& a, double t) { return a.stamp < t; });
    if (it != b.samples.end() && it->stamp == stamp) {
      it->values = std::move(sample.values);
      result = PushResult::kReplaced;
    } else {
      b.samples.insert(it, std::move(sample));
    }
  }
  const double newest = b.samples.back().stamp;
  while (!b.samples.empty() && b.samples.front().stamp < newest - horizon) b.samples.pop_front();
  return result;
}

StreamWindow SpectralWindow::window(int stream, double t) const {
  const StreamSpec& s = spec(stream);
  const Buffer& b = buffers_[static_cast<std::size_t>(stream)];
  StreamWindow out;
  std::ostringstream why;
  if (!std::isfinite(t)) {
    out.message = "query time is not finite";
    return out;
  }
  // Newest sample at or before t.
  auto end_it = std::upper_bound(b.samples.begin(), b.samples.end(), t,
                                 [](double q, const Sample& a) { return q < a.stamp; });
  if (end_it == b.samples.begin()) {
    why << "stream '" << s.name << "' has no sample at or before t=" << t << " s";
    out.message = why.str();
    return out;
  }
  const std::size_t last = static_cast<std::size_t>(end_it - b.samples.begin()) - 1;
  const double end = b.samples[last].stamp;
  out.end_stamp = end;
  if (t - end > params_.max_latency) {
    out.status = WindowStatus::kStale;
    why << "stream '" << s.name << "': newest sample at " << end << " s is " << (t - end)
        << " s older than the query t=" << t << " s (max_latency " << params_.max_latency << " s)";
    out.message = why.str();
    return out;
  }
  const int n = windowLength(stream);
  const double period = 1.0 / s.rate;
  const double start = end - (n - 1) * period;
  const double oldest = b.samples.front().stamp;
  if (oldest > start + period + kSnap) {
    out.status = WindowStatus::kNotEnoughHistory;
    why << "stream '" << s.name << "' has " << (end - oldest) << " s of history, the window needs "
        << (n - 1) * period << " s";
    out.message = why.str();
    return out;
  }
  // First sample that matters: the last one at or before `start` (or the oldest).
  std::size_t first = 0;
  {
    auto it = std::upper_bound(b.samples.begin(), b.samples.begin() + static_cast<long>(last) + 1, start,
                               [](double q, const Sample& a) { return q < a.stamp; });
    if (it != b.samples.begin()) first = static_cast<std::size_t>(it - b.samples.begin()) - 1;
  }
  const double max_gap = params_.max_gap_periods * period;
  for (std::size_t i = first; i < last; ++i) {
    const double gap = b.samples[i + 1].stamp - b.samples[i].stamp;
    if (gap > max_gap + kSnap) {
      out.status = WindowStatus::kGap;
      why << "stream '" << s.name << "': no sample for " << gap << " s between " << b.samples[i].stamp
          << " and " << b.samples[i + 1].stamp << " s (max gap " << max_gap << " s)";
      out.message = why.str();
      return out;
    }
  }

  out.samples.resize(n, s.channels);
  std::size_t j = first;
  for (int i = 0; i < n; ++i) {
    const double g = start + i * period;
    while (j < last && b.samples[j + 1].stamp <= g + kSnap) ++j;
    const Sample& a = b.samples[j];
    if (g <= a.stamp + kSnap || j == last) {
      out.samples.row(i) = a.values.transpose();  // on the grid, before the oldest, or at the end
    } else {
      const Sample& c = b.samples[j + 1];
      const double alpha = (g - a.stamp) / (c.stamp - a.stamp);
      out.samples.row(i) = ((1.0 - alpha) * a.values + alpha * c.values).transpose();
    }
  }
  out.spectrum = periodogram(out.samples, s.rate);
  const int bins = binCount(stream);
  if (bins < out.spectrum.freqs.size()) {
    out.spectrum.freqs.conservativeResize(bins);
    out.spectrum.psd.conservativeResize(bins, Eigen::NoChange);
  }
  // Defensive: with samples bounded by kMaxAbsValue the PSD stays far below float32's range, but a
  // window that is published as good must be finite as the message carries it.
  if (!(out.spectrum.psd.array().abs() <= static_cast<double>(std::numeric_limits<float>::max())).all()) {
    out.status = WindowStatus::kNotFinite;
    why << "stream '" << s.name << "': the spectrum is not finite in float32 (samples in ["
        << out.samples.minCoeff() << ", " << out.samples.maxCoeff() << "])";
    out.message = why.str();
    out.samples.resize(0, 0);
    out.spectrum = Spectrum{};
    return out;
  }
  out.status = WindowStatus::kOk;
  return out;
}

std::vector<StreamWindow> SpectralWindow::windows(double t) const {
  std::vector<StreamWindow> out;
  out.reserve(streams_.size());
  for (std::size_t i = 0; i < streams_.size(); ++i) out.push_back(window(static_cast<int>(i), t));
  return out;
}

}  // namespace core
}  // namespace sterling
