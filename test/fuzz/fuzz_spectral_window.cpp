// SpectralWindow: arbitrary streams and parameters, then an arbitrary sequence of pushes (with and
// without a clock `now`, any stamps, values and counts), window queries and clears. Contract: the
// constructor throws std::invalid_argument or succeeds; pushes never throw for a known stream
// (std::out_of_range for an unknown one); a kOk window has n x channels finite samples and
// binCount x channels non-negative PSD values.
#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "sterling/core/spectral_window.hpp"

using namespace sterling;

namespace {

void checkWindow(const core::SpectralWindow& sw, int s, double t, const core::StreamWindow& w) {
  if (w.status != core::WindowStatus::kOk) {
    FUZZ_CHECK(!w.message.empty(), "status %s without a message", core::toString(w.status));
    return;
  }
  const int n = sw.windowLength(s), c = sw.streams()[static_cast<std::size_t>(s)].channels, b = sw.binCount(s);
  FUZZ_CHECK(w.samples.rows() == n && w.samples.cols() == c, "samples %ld x %ld, expected %d x %d",
             static_cast<long>(w.samples.rows()), static_cast<long>(w.samples.cols()), n, c);
  FUZZ_CHECK(w.samples.allFinite(), "non-finite resampled values");
  FUZZ_CHECK(w.spectrum.freqs.size() == b && w.spectrum.psd.rows() == b && w.spectrum.psd.cols() == c,
             "spectrum %ld bins (psd %ld x %ld), expected %d x %d", static_cast<long>(w.spectrum.freqs.size()),
             static_cast<long>(w.spectrum.psd.rows()), static_cast<long>(w.spectrum.psd.cols()), b, c);
  // Values beyond kMaxAbsValue are rejected at push, so a kOk PSD is finite even in float32.
  FUZZ_CHECK(w.samples.cwiseAbs().maxCoeff() <= core::SpectralWindow::kMaxAbsValue, "a sample beyond kMaxAbsValue kept");
  FUZZ_CHECK(w.spectrum.psd.cwiseAbs().maxCoeff() <= 3.4e38, "PSD beyond float32: max %g", w.spectrum.psd.maxCoeff());
  FUZZ_CHECK(w.spectrum.psd.allFinite() && (w.spectrum.psd.array() >= 0.0).all(),
             "PSD not finite or negative: min %g max %g, samples in [%g, %g], %ld x %ld", w.spectrum.psd.minCoeff(),
             w.spectrum.psd.maxCoeff(), w.samples.minCoeff(), w.samples.maxCoeff(), static_cast<long>(w.samples.rows()),
             static_cast<long>(w.samples.cols()));
  FUZZ_CHECK(w.end_stamp <= t, "window ends at %.17g after the query %.17g", w.end_stamp, t);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  core::SpectralWindowParams p;
  p.window = in.real(0.0, 4.0);
  p.max_latency = in.real(0.0, 1.0);
  p.max_gap_periods = in.real(0.5, 10.0);
  p.history = in.real(0.0, 3.0);
  p.max_future = in.real(0.0, 2.0);
  static const char* kNames[] = {"imu", "joints", "feet", "odom", ""};
  std::vector<core::StreamSpec> streams(1 + in.u8() % 4);
  for (auto& s : streams) {
    s.name = kNames[in.u8() % 5];
    s.rate = in.real(1.0, 400.0);
    s.channels = in.integer(0, 6);
    s.bins = in.integer(-1, 200);
  }
  std::optional<core::SpectralWindow> sw;
  try {
    sw.emplace(streams, p);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const int count = static_cast<int>(streams.size());
  for (int i = 0; i < count; ++i) {
    FUZZ_CHECK(sw->windowLength(i) >= 2, "window of %d samples accepted", sw->windowLength(i));
    // The constructor allows 4M-sample windows; each query costs a DFT of that size: keep runs fast.
    if (sw->windowLength(i) > 4096) return 0;
  }

  double now = in.real(0.0, 100.0), stamp = now;
  std::vector<double> values;
  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    const int sel = (op >> 4) % (count + 1);
    const int s = sel == count ? in.integer(-2, count + 2) : sel;  // sometimes an unknown stream
    // op: bits 4-7 the stream (count = an arbitrary index), bit 3 a flag, bits 0-2 the action.
    switch (op & 0x07) {
      case 0:
      case 1:
      case 2:
      case 6:
      case 7: {  // push: mostly a regular stream, sometimes any stamp / count / values
        const std::uint8_t how = in.u8();
        stamp = how < 0xc0 ? stamp + in.real(0.0, 0.05) : in.real(stamp - 10.0, stamp + 10.0);
        const int known = s >= 0 && s < count ? streams[static_cast<std::size_t>(s)].channels : 1;
        // (A stream may have millions of channels: then only short, refused pushes.)
        const std::size_t n = (how & 0x0f) == 0x0f || known > 64 ? in.u8() % 10 : static_cast<std::size_t>(known);
        values.resize(n);
        for (double& v : values) v = in.real(-10.0, 10.0);
        const bool with_clock = (how & 0x10) != 0;
        if (with_clock) now = (how & 0x20) ? in.real(now - 5.0, now + 5.0) : stamp + in.real(-0.1, 0.3);
        try {
          const auto r = with_clock ? sw->push(s, stamp, values.data(), values.size(), now)
                                    : sw->push(s, stamp, values.data(), values.size());
          FUZZ_CHECK(s >= 0 && s < count, "push to stream %d of %d did not throw", s, count);
          if (r == core::SpectralWindow::PushResult::kFuture)
            FUZZ_CHECK(with_clock && stamp > now + p.max_future, "kFuture for stamp %.17g at now %.17g", stamp, now);
          if (r == core::SpectralWindow::PushResult::kAccepted || r == core::SpectralWindow::PushResult::kReplaced)
            FUZZ_CHECK(std::isfinite(stamp) && n == static_cast<std::size_t>(known) &&
                           std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); }),
                       "a bad sample was stored");
        } catch (const std::out_of_range&) {
          FUZZ_CHECK(s < 0 || s >= count, "push to a known stream %d threw", s);
        }
        break;
      }
      case 3: {  // one window
        const double t = (op & 0x08) ? in.real(stamp - 5.0, stamp + 5.0) : stamp;
        try {
          checkWindow(*sw, s, t, sw->window(s, t));
          FUZZ_CHECK(s >= 0 && s < count, "window of stream %d of %d did not throw", s, count);
        } catch (const std::out_of_range&) {
          FUZZ_CHECK(s < 0 || s >= count, "window of a known stream %d threw", s);
        }
        break;
      }
      case 4: {  // all windows
        const double t = (op & 0x08) ? in.real(stamp - 5.0, stamp + 5.0) : stamp;
        const auto all = sw->windows(t);
        FUZZ_CHECK(static_cast<int>(all.size()) == count, "%zu windows for %d streams", all.size(), count);
        for (int i = 0; i < count; ++i) checkWindow(*sw, i, t, all[static_cast<std::size_t>(i)]);
        break;
      }
      case 5:
        if (op & 0x08) sw->clear();
        for (int i = 0; i < count; ++i) (void)sw->bufferedSamples(i), (void)sw->droppedSamples(i);
        break;
    }
  }
  return 0;
}
