#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sterling/core/spectral_window.hpp"

using sterling::core::periodogram;

TEST(Periodogram, SinusoidPeaksAtItsBinWithItsPower) {
  const int n = 400;
  const double fs = 200.0, a = 0.7;
  const int k = 37;  // 18.5 Hz
  Eigen::MatrixXd x(n, 1);
  for (int i = 0; i < n; ++i) x(i, 0) = 3.0 + a * std::sin(2 * M_PI * k * i / n + 0.4);
  const auto s = periodogram(x, fs);
  ASSERT_EQ(s.freqs.size(), n / 2 + 1);
  EXPECT_NEAR(s.freqs(k), 18.5, 1e-12);
  Eigen::Index peak;
  s.psd.col(0).maxCoeff(&peak);
  EXPECT_EQ(peak, k);
  // One-sided density: A^2 / 2 of power in one bin of width fs / n.
  EXPECT_NEAR(s.psd(k, 0), a * a / 2.0 / (fs / n), 1e-9);
  // Parseval: the PSD integrates to the (detrended) variance.
  EXPECT_NEAR(s.psd.sum() * fs / n, a * a / 2.0, 1e-9);
  EXPECT_NEAR(s.psd(0, 0), 0.0, 1e-20);  // constant offset removed
}

TEST(Periodogram, NyquistBinIsNotDoubledForEvenLength) {
  const int n = 64;
  Eigen::MatrixXd x(n, 1);
  for (int i = 0; i < n; ++i) x(i, 0) = (i % 2 ? -1.0 : 1.0);
  const auto s = periodogram(x, 10.0);
  EXPECT_NEAR(s.psd(n / 2, 0), 1.0 / (10.0 / n), 1e-9);  // all the power (1) in the last bin
  EXPECT_NEAR(s.freqs(n / 2), 5.0, 1e-12);
}

TEST(Periodogram, OddLengthAndChannelsAreIndependent) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  const int n = 51;
  Eigen::MatrixXd x(n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 3; ++j) x(i, j) = g(rng);
  const auto all = periodogram(x, 25.0);
  ASSERT_EQ(all.psd.rows(), 26);
  ASSERT_EQ(all.psd.cols(), 3);
  for (int j = 0; j < 3; ++j) {
    const auto one = periodogram(x.col(j), 25.0);
    EXPECT_TRUE(one.psd.col(0).isApprox(all.psd.col(j), 1e-12));
  }
  EXPECT_NEAR(all.freqs(25), 25.0 * 25 / 51, 1e-12);
}

TEST(Periodogram, SingleSampleIsZero) {
  const auto s = periodogram(Eigen::MatrixXd::Constant(1, 2, 5.0), 100.0);
  ASSERT_EQ(s.psd.rows(), 1);
  EXPECT_EQ(s.psd(0, 0), 0.0);
}

TEST(Periodogram, RejectsBadInput) {
  EXPECT_THROW(periodogram(Eigen::MatrixXd(0, 1), 10.0), std::invalid_argument);
  EXPECT_THROW(periodogram(Eigen::MatrixXd(5, 0), 10.0), std::invalid_argument);
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(8, 1);
  EXPECT_THROW(periodogram(x, 0.0), std::invalid_argument);
  EXPECT_THROW(periodogram(x, NAN), std::invalid_argument);
  x(3, 0) = NAN;
  EXPECT_THROW(periodogram(x, 10.0), std::invalid_argument);
}
