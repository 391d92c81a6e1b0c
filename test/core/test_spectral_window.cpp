#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sterling/core/spectral_window.hpp"

using namespace sterling::core;

namespace {

// IMU (3 channels at 200 Hz) and legs (2 channels at 25 Hz), 2 s window.
SpectralWindow makeWindow(SpectralWindowParams params = {}) {
  return SpectralWindow({{"imu", 200.0, 3, 0}, {"legs", 25.0, 2, 25}}, params);
}

Eigen::Vector3d imuSample(double t) {
  return Eigen::Vector3d(std::sin(2 * M_PI * 12.0 * t), 0.5 * std::cos(2 * M_PI * 31.0 * t), 9.81 + 0.1 * t);
}

}  // namespace

TEST(SpectralWindow, RegularStreamGivesTheLastMessagesUnchanged) {
  SpectralWindow w = makeWindow();
  std::vector<double> stamps;
  for (int i = 0; i < 700; ++i) {
    const double t = 100.0 + i / 200.0;
    stamps.push_back(t);
    ASSERT_EQ(w.push(0, t, imuSample(t)), SpectralWindow::PushResult::kAccepted);
  }
  const double t = stamps.back() + 0.003;  // query a little after the newest sample
  const StreamWindow win = w.window(0, t);
  ASSERT_EQ(win.status, WindowStatus::kOk) << win.message;
  ASSERT_EQ(win.samples.rows(), 400);
  EXPECT_DOUBLE_EQ(win.end_stamp, stamps.back());
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d want = imuSample(stamps[700 - 400 + i]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(win.samples(i, c), want(c)) << "sample " << i;  // exact copies
  }
  // Spectrum: 201 bins, the 12 Hz line in channel 0 and the 31 Hz line in channel 1.
  ASSERT_EQ(win.spectrum.psd.rows(), 201);
  Eigen::Index k0, k1;
  win.spectrum.psd.col(0).maxCoeff(&k0);
  win.spectrum.psd.col(1).maxCoeff(&k1);
  EXPECT_NEAR(win.spectrum.freqs(k0), 12.0, 1e-9);
  EXPECT_NEAR(win.spectrum.freqs(k1), 31.0, 1e-9);
  const auto direct = periodogram(win.samples, 200.0);
  EXPECT_TRUE(direct.psd.isApprox(win.spectrum.psd, 1e-14));
}

TEST(SpectralWindow, JitteredAndOutOfOrderSamplesAreResampledToTheGrid) {
  SpectralWindow ordered = makeWindow(), shuffled = makeWindow();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.0008, 0.0008);
  std::vector<std::pair<double, Eigen::Vector3d>> msgs;
  for (int i = 0; i < 500; ++i) {
    const double t = 5.0 + i / 200.0 + (i == 499 ? 0.0 : jitter(rng));
    msgs.emplace_back(t, imuSample(t));
  }
  for (const auto& m : msgs) ordered.push(0, m.first, m.second);
  // Deliver in small shuffled bursts (late messages), as a bag with several publishers does.
  auto late = msgs;
  for (std::size_t i = 0; i + 4 < late.size(); i += 4) std::shuffle(late.begin() + i, late.begin() + i + 4, rng);
  for (const auto& m : late) shuffled.push(0, m.first, m.second);
  const double t = msgs.back().first;
  const StreamWindow a = ordered.window(0, t), b = shuffled.window(0, t);
  ASSERT_EQ(a.status, WindowStatus::kOk) << a.message;
  ASSERT_EQ(b.status, WindowStatus::kOk) << b.message;
  EXPECT_TRUE(a.samples.isApprox(b.samples, 1e-15));
  // Interpolated values follow the true signal at the grid times (12 Hz line: error << amplitude).
  for (int i = 0; i < 400; ++i) {
    const double g = t - (399 - i) / 200.0;
    EXPECT_NEAR(a.samples(i, 0), imuSample(g)(0), 0.03) << "grid sample " << i;
  }
}

TEST(SpectralWindow, ReportsMissingStaleGappyAndShortData) {
  SpectralWindow w = makeWindow();
  EXPECT_EQ(w.window(0, 10.0).status, WindowStatus::kNoData);
  for (int i = 0; i < 200; ++i) w.push(0, 10.0 + i / 200.0, imuSample(i / 200.0));  // 1 s only
  const StreamWindow short_win = w.window(0, 11.0);
  EXPECT_EQ(short_win.status, WindowStatus::kNotEnoughHistory);
  EXPECT_NE(short_win.message.find("imu"), std::string::npos);
  EXPECT_EQ(w.window(0, 9.0).status, WindowStatus::kNoData);  // before the first sample
  for (int i = 200; i < 500; ++i) w.push(0, 10.0 + i / 200.0, imuSample(i / 200.0));
  EXPECT_EQ(w.window(0, 12.5).status, WindowStatus::kOk);
  const StreamWindow stale = w.window(0, 13.0);  // newest at 12.495 s, 0.5 s before
  EXPECT_EQ(stale.status, WindowStatus::kStale);
  EXPECT_NE(stale.message.find("12.495"), std::string::npos) << stale.message;
  // A 0.1 s hole (20 periods) inside the window.
  for (int i = 520; i < 800; ++i) w.push(0, 10.0 + i / 200.0, imuSample(i / 200.0));
  EXPECT_EQ(w.window(0, 10.0 + 799 / 200.0).status, WindowStatus::kGap);
  // Once the hole has left the window the stream is fine again.
  for (int i = 800; i < 1000; ++i) w.push(0, 10.0 + i / 200.0, imuSample(i / 200.0));
  EXPECT_EQ(w.window(0, 10.0 + 999 / 200.0).status, WindowStatus::kOk);
}

TEST(SpectralWindow, BinsAndWindowLengthPerStream) {
  SpectralWindow w = makeWindow();
  EXPECT_EQ(w.windowLength(0), 400);
  EXPECT_EQ(w.binCount(0), 201);
  EXPECT_EQ(w.windowLength(1), 50);
  EXPECT_EQ(w.binCount(1), 25);
  for (int i = 0; i < 60; ++i) w.push(1, i / 25.0, Eigen::Vector2d(std::sin(i * 0.7), i % 3).eval());
  const StreamWindow win = w.window(1, 59 / 25.0);
  ASSERT_EQ(win.status, WindowStatus::kOk) << win.message;
  EXPECT_EQ(win.spectrum.psd.rows(), 25);
  EXPECT_EQ(win.spectrum.psd.cols(), 2);
  EXPECT_EQ(win.spectrum.freqs.size(), 25);
  const auto windows = w.windows(59 / 25.0);
  ASSERT_EQ(windows.size(), 2u);
  EXPECT_EQ(windows[0].status, WindowStatus::kNoData);
  EXPECT_EQ(windows[1].status, WindowStatus::kOk);
}

TEST(SpectralWindow, ImplausibleMagnitudesAreRejectedSoThePublishedSpectrumStaysFinite) {
  // A driver's "unknown" (+-DBL_MAX) or 1e20 would square past float32 in the published PSD.
  SpectralWindow w = makeWindow();
  const double huge[3] = {1.0, std::numeric_limits<double>::max(), 2.0};
  const double big[3] = {1e20, 0.0, 0.0};
  EXPECT_EQ(w.push(0, 1.0, huge, 3), SpectralWindow::PushResult::kRejected);
  EXPECT_EQ(w.push(0, 1.0, big, 3), SpectralWindow::PushResult::kRejected);
  EXPECT_EQ(w.bufferedSamples(0), 0u);
  // The largest accepted values, alternating: the window is good and its PSD fits a float32.
  const int n = w.windowLength(0);
  const double rate = w.streams()[0].rate;
  for (int i = 0; i < n + 5; ++i) {
    const double v = (i % 2 ? 1.0 : -1.0) * SpectralWindow::kMaxAbsValue;
    const double x[3] = {v, -v, v};
    ASSERT_EQ(w.push(0, i / rate, x, 3), SpectralWindow::PushResult::kAccepted);
  }
  const StreamWindow win = w.window(0, (n + 4) / rate);
  ASSERT_EQ(win.status, WindowStatus::kOk) << win.message;
  EXPECT_TRUE(win.spectrum.psd.allFinite());
  EXPECT_LE(win.spectrum.psd.maxCoeff(), static_cast<double>(std::numeric_limits<float>::max()));
  EXPECT_STREQ(toString(WindowStatus::kNotFinite), "not_finite");
}

TEST(SpectralWindow, BadSamplesAreRejectedNotStored) {
  SpectralWindow w = makeWindow();
  const double bad[3] = {1.0, NAN, 2.0};
  const double good[3] = {1.0, 2.0, 3.0};
  EXPECT_EQ(w.push(0, 1.0, bad, 3), SpectralWindow::PushResult::kRejected);
  EXPECT_EQ(w.push(0, NAN, good, 3), SpectralWindow::PushResult::kRejected);
  EXPECT_EQ(w.push(0, 1.0, good, 2), SpectralWindow::PushResult::kRejected);  // wrong channel count
  EXPECT_EQ(w.push(0, 1.0, nullptr, 3), SpectralWindow::PushResult::kRejected);
  EXPECT_EQ(w.bufferedSamples(0), 0u);
  EXPECT_EQ(w.droppedSamples(0), 4u);
  EXPECT_EQ(w.push(0, 1.0, good, 3), SpectralWindow::PushResult::kAccepted);
  EXPECT_EQ(w.push(0, 1.0, good, 3), SpectralWindow::PushResult::kReplaced);
  EXPECT_EQ(w.push(0, 10.0, good, 3), SpectralWindow::PushResult::kAccepted);
  EXPECT_EQ(w.push(0, 2.0, good, 3), SpectralWindow::PushResult::kTooOld);  // beyond the 3.2 s history
  EXPECT_THROW(w.push(5, 1.0, good, 3), std::out_of_range);
  EXPECT_THROW(w.window(-1, 1.0), std::out_of_range);
  EXPECT_EQ(w.window(0, NAN).status, WindowStatus::kNoData);
  EXPECT_EQ(w.streamIndex("legs"), 1);
  EXPECT_EQ(w.streamIndex("feet"), -1);
}

TEST(SpectralWindow, RejectsBadConfiguration) {
  EXPECT_THROW(SpectralWindow({}, {}), std::invalid_argument);
  EXPECT_THROW(SpectralWindow({{"imu", 0.0, 3, 0}}), std::invalid_argument);
  EXPECT_THROW(SpectralWindow({{"imu", 200.0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(SpectralWindow({{"imu", 200.0, 3, 0}, {"imu", 25.0, 3, 0}}), std::invalid_argument);
  EXPECT_THROW(SpectralWindow({{"imu", 200.0, 3, 500}}), std::invalid_argument);  // 201 bins at most
  EXPECT_THROW(SpectralWindow({{"", 200.0, 3, 0}}), std::invalid_argument);
  EXPECT_THROW(SpectralWindow({{"slow", 0.5, 1, 0}}), std::invalid_argument);  // 1 sample per window
  SpectralWindowParams p;
  p.window = -2.0;
  EXPECT_THROW(SpectralWindow({{"imu", 200.0, 3, 0}}, p), std::invalid_argument);
  p = SpectralWindowParams{};
  p.max_gap_periods = 0.5;
  EXPECT_THROW(SpectralWindow({{"imu", 200.0, 3, 0}}, p), std::invalid_argument);
}

TEST(SpectralWindow, FutureSamplesAreRefusedAgainstTheClock) {
  SpectralWindowParams p;
  p.max_future = 0.5;
  SpectralWindow w({{"imu", 100.0, 1, 0}}, p);
  const double v = 1.0;
  // One sample stamped 20 s ahead must not starve the stream (everything after it would be "late").
  EXPECT_EQ(w.push(0, 30.0, &v, 1, 10.0), SpectralWindow::PushResult::kFuture);
  for (int i = 0; i <= 300; ++i) {
    const double t = 10.0 + i * 0.01;
    const double x = std::sin(t * 7.0);
    ASSERT_EQ(w.push(0, t, &x, 1, t), SpectralWindow::PushResult::kAccepted) << i;
  }
  EXPECT_EQ(w.window(0, 13.0).status, WindowStatus::kOk);
}

TEST(SpectralWindow, TimeJumpingBackClearsTheBuffers) {
  SpectralWindow w({{"imu", 100.0, 1, 0}});
  for (int i = 0; i <= 300; ++i) {
    const double t = 100.0 + i * 0.01, x = 0.5;
    w.push(0, t, &x, 1, t);
  }
  ASSERT_EQ(w.window(0, 103.0).status, WindowStatus::kOk);
  // A bag loops: the clock and the stamps restart at 1 s.
  const double x = 0.5;
  EXPECT_EQ(w.push(0, 1.0, &x, 1, 1.0), SpectralWindow::PushResult::kAccepted);
  EXPECT_TRUE(w.lastPushClearedBuffers());
  EXPECT_EQ(w.bufferedSamples(0), 1u);
  for (int i = 1; i <= 300; ++i) {
    const double t = 1.0 + i * 0.01;
    w.push(0, t, &x, 1, t);
  }
  EXPECT_EQ(w.window(0, 4.0).status, WindowStatus::kOk);
}
