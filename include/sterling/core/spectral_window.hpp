// Inertial-proprioceptive-tactile (IPT) spectral windowing: per-stream ring buffers of timestamped
// samples, resampled to a fixed-length window and turned into a one-sided power spectral density.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <string>
#include <vector>

namespace sterling {
namespace core {

/// One-sided PSD, numerically equal to scipy.signal.periodogram(x, fs, axis=0) with its defaults
/// (boxcar window, constant detrend, nfft = n, density scaling): freqs has n/2+1 entries
/// (k * fs / n), psd is (n/2+1) x channels in units^2/Hz.
struct Spectrum {
  Eigen::VectorXd freqs;
  Eigen::MatrixXd psd;
};

/// @param x n x c samples (n >= 1, c >= 1, all finite). @param fs sample rate in Hz (> 0).
/// @throws std::invalid_argument for empty input, non-finite values or a bad rate.
Spectrum periodogram(const Eigen::MatrixXd& x, double fs);

/// A stream of samples at a nominal rate: IMU, joint states, foot states, wheel odometry...
struct StreamSpec {
  std::string name;
  double rate = 0.0;  ///< Hz, nominal; the window holds round(window * rate) samples
  int channels = 0;
  int bins = 0;       ///< PSD bins kept from 0 Hz up (0 = all n/2+1)
};

struct SpectralWindowParams {
  double window = 2.0;           ///< s, history turned into one spectrum
  double max_latency = 0.2;      ///< s; newest sample older than this before the query -> kStale
  double max_gap_periods = 4.0;  ///< a gap between samples longer than this many nominal periods
                                 ///< inside the window -> kGap
  double history = 1.0;          ///< s kept beyond window + max_latency for late messages
  double max_future = 0.5;       ///< s; with a clock, samples stamped further ahead of it are refused, and
                                 ///< buffered samples that far ahead mean the clock jumped back (cleared)
  void validate() const;         ///< throws std::invalid_argument naming the field
};

enum class WindowStatus {
  kOk,                ///< samples and psd are filled
  kNoData,            ///< the stream has no sample at or before the query time
  kNotEnoughHistory,  ///< the stream started less than one window before the query
  kStale,             ///< the newest sample is older than max_latency
  kGap,               ///< samples are missing inside the window
  kNotFinite,         ///< the spectrum overflows (float32, as published): never expected for accepted samples
};
const char* toString(WindowStatus status);

struct StreamWindow {
  WindowStatus status = WindowStatus::kNoData;
  std::string message;      ///< human-readable reason when status != kOk
  double end_stamp = 0.0;   ///< s, stamp of the last resampled sample
  Eigen::MatrixXd samples;  ///< n x channels, oldest first (only when kOk)
  Spectrum spectrum;        ///< bins x channels (only when kOk)
};

/// Resampling rule (documented in the README): the window ends at the newest sample at or before
/// the query time t and holds n = round(window * rate) samples spaced 1/rate apart, oldest first.
/// Each is linearly interpolated between the two received samples around its time (samples on the
/// nominal grid are copied exactly, so a regular stream gives the last n messages unchanged). A
/// grid time up to one period before the oldest sample takes the oldest value. Late (out-of-order)
/// samples are inserted in stamp order while they are within the kept history; a sample with the
/// stamp of one already buffered replaces it; older ones are dropped and counted.
class SpectralWindow {
 public:
  enum class PushResult { kAccepted, kReplaced, kTooOld, kRejected, kFuture };

  /// @throws std::invalid_argument for a bad parameter, an empty stream list, duplicate names, a
  ///         stream with a non-positive rate or channel count, or a window shorter than 2 samples.
  SpectralWindow(std::vector<StreamSpec> streams, const SpectralWindowParams& params = {});

  /// Index of a stream by name; -1 when unknown.
  int streamIndex(const std::string& name) const;

  /// Values beyond this magnitude are no sensor's (IMU, joint, foot-force units are far below):
  /// drivers use +-DBL_MAX for "unknown", and their squares overflow the published float32 PSD.
  static constexpr double kMaxAbsValue = 1e9;

  /// Adds one sample. Non-finite stamps, non-finite values or values beyond +-kMaxAbsValue and a
  /// wrong channel count are rejected (never stored); an unknown stream index throws std::out_of_range.
  PushResult push(int stream, double stamp, const double* values, std::size_t count);
  /// Same, judged against the clock `now` (s): a sample stamped more than max_future after it is
  /// refused (kFuture) so one bad stamp cannot starve the stream; when any buffered sample is that
  /// far ahead of the clock, the clock jumped back (a looping bag): every buffer is cleared first.
  PushResult push(int stream, double stamp, const double* values, std::size_t count, double now);
  /// True when the last push with a clock cleared the buffers because time jumped back.
  bool lastPushClearedBuffers() const { return cleared_; }
  PushResult push(int stream, double stamp, const Eigen::VectorXd& values) {
    return push(stream, stamp, values.data(), static_cast<std::size_t>(values.size()));
  }

  /// The window of one stream ending at or before time t (s).
  StreamWindow window(int stream, double t) const;
  /// All streams' windows at time t, in stream order.
  std::vector<StreamWindow> windows(double t) const;

  int windowLength(int stream) const;  ///< n, samples
  int binCount(int stream) const;      ///< PSD bins returned
  const std::vector<StreamSpec>& streams() const { return streams_; }
  const SpectralWindowParams& params() const { return params_; }
  std::size_t bufferedSamples(int stream) const;
  std::size_t droppedSamples(int stream) const;  ///< too old or rejected
  void clear();

 private:
  struct Sample {
    double stamp;
    Eigen::VectorXd values;
  };
  struct Buffer {
    std::deque<Sample> samples;  // sorted by stamp
    std::size_t dropped = 0;
  };
  const StreamSpec& spec(int stream) const;

  std::vector<StreamSpec> streams_;
  SpectralWindowParams params_;
  std::vector<Buffer> buffers_;
  bool cleared_ = false;
};

}  // namespace core
}  // namespace sterling
