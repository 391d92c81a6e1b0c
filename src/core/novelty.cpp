#include "sterling/core/novelty.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sterling {
namespace core {

namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Nearest-rank quantile (q = 1: the maximum).
float quantileOf(std::vector<float> v, double q) {
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::max(0.0, std::ceil(q * v.size()) - 1.0)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

void NoveltyParams::validate() const {
  if (!(novel_cost >= 0.0 && novel_cost <= 1.0))
    throw std::invalid_argument("novel_cost must be in [0, 1], got " + std::to_string(novel_cost));
}

void NoveltyBank::validate(bool need_threshold) const {
  if (dim < 1) throw std::invalid_argument("novelty bank: dim must be >= 1");
  if (bank.empty() || bank.size() % static_cast<std::size_t>(dim) != 0)
    throw std::invalid_argument("novelty bank: " + std::to_string(bank.size()) + " values are not rows of " +
                                std::to_string(dim));
  if (k < 1) throw std::invalid_argument("novelty bank: k must be >= 1, got " + std::to_string(k));
  if (size() < k)
    throw std::invalid_argument("novelty bank: " + std::to_string(size()) + " features, fewer than k = " + std::to_string(k));
  for (float v : bank)
    if (!std::isfinite(v)) throw std::invalid_argument("novelty bank: a feature is not finite");
  if (need_threshold && !(threshold > 0.0f && std::isfinite(threshold)))
    throw std::invalid_argument("novelty bank: the threshold must be a positive finite distance, got " +
                                std::to_string(threshold));
}

std::vector<float> kthNeighbourDistances(const NoveltyBank& b, const float* features, int n) {
  b.validate(false);
  if (n < 0) throw std::invalid_argument("novelty: n must be >= 0");
  std::vector<float> out(static_cast<std::size_t>(n));
  if (n == 0) return out;
  const Eigen::Map<const RowMatrix> f(features, n, b.dim), bank(b.bank.data(), b.size(), b.dim);
  const Eigen::VectorXf bank_sq = bank.rowwise().squaredNorm();
  // |f - b|^2 = |f|^2 + |b|^2 - 2 f.b, one matrix product per block of features (bounded memory).
  constexpr int kBlock = 256;
  std::vector<float> row(static_cast<std::size_t>(b.size()));
  for (int i0 = 0; i0 < n; i0 += kBlock) {
    const int m = std::min(kBlock, n - i0);
    const RowMatrix dot = f.middleRows(i0, m) * bank.transpose();
    for (int i = 0; i < m; ++i) {
      const float fsq = f.row(i0 + i).squaredNorm();
      if (!std::isfinite(fsq)) {
        out[static_cast<std::size_t>(i0 + i)] = std::numeric_limits<float>::infinity();
        continue;
      }
      for (int j = 0; j < b.size(); ++j) row[static_cast<std::size_t>(j)] = fsq + bank_sq[j] - 2.0f * dot(i, j);
      std::nth_element(row.begin(), row.begin() + (b.k - 1), row.end());
      out[static_cast<std::size_t>(i0 + i)] = std::sqrt(std::max(0.0f, row[static_cast<std::size_t>(b.k - 1)]));
    }
  }
  return out;
}

float calibrateNoveltyThreshold(const NoveltyBank& bank, const float* features, int n, double quantile) {
  if (!(quantile > 0.0 && quantile <= 1.0))
    throw std::invalid_argument("calibrateNoveltyThreshold: quantile must be in (0, 1], got " + std::to_string(quantile));
  std::vector<float> d = kthNeighbourDistances(bank, features, n);
  d.erase(std::remove_if(d.begin(), d.end(), [](float v) { return !std::isfinite(v); }), d.end());
  if (d.empty()) throw std::invalid_argument("calibrateNoveltyThreshold: no finite held-out feature");
  // A threshold of 0 (held-out features identical to bank features) would make everything novel.
  return std::max(quantileOf(d, quantile), 1e-6f);
}

NoveltyDetector::NoveltyDetector(NoveltyBank bank) : bank_(std::move(bank)) { bank_.validate(true); }

std::vector<float> NoveltyDetector::scores(const float* features, int n) const {
  std::vector<float> d = kthNeighbourDistances(bank_, features, n);
  for (float& v : d) v /= bank_.threshold;
  return d;
}

std::vector<uint8_t> NoveltyDetector::apply(const float* features, int n, float novel_cost, std::vector<float>& costs) const {
  if (static_cast<int>(costs.size()) != n)
    throw std::invalid_argument("novelty: " + std::to_string(costs.size()) + " costs for " + std::to_string(n) + " features");
  if (!(novel_cost >= 0.0f && novel_cost <= 1.0f)) throw std::invalid_argument("novelty: novel_cost must be in [0, 1]");
  const std::vector<float> s = scores(features, n);
  std::vector<uint8_t> novel(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i)
    if (costs[static_cast<std::size_t>(i)] >= 0.0f && s[static_cast<std::size_t>(i)] > 1.0f) {
      novel[static_cast<std::size_t>(i)] = 1;
      costs[static_cast<std::size_t>(i)] = novel_cost;
    }
  return novel;
}

}  // namespace core
}  // namespace sterling
