#include "sterling/core/preference_order.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

bool isId(const std::string& t) {
  if (t.empty() || t.size() > 6) return false;
  for (char c : t)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

}  // namespace

void FeatureClusters::validate() const {
  if (dim < 1) throw std::invalid_argument("FeatureClusters: dim must be >= 1");
  if (centers.empty() || centers.size() % static_cast<std::size_t>(dim) != 0)
    throw std::invalid_argument("FeatureClusters: " + std::to_string(centers.size()) + " centre values are not rows of " +
                                std::to_string(dim));
  for (float v : centers)
    if (!std::isfinite(v)) throw std::invalid_argument("FeatureClusters: a centre is not finite");
  if (!names.empty() && static_cast<int>(names.size()) != size())
    throw std::invalid_argument("FeatureClusters: " + std::to_string(names.size()) + " names for " +
                                std::to_string(size()) + " clusters");
}

int FeatureClusters::nearest(const float* feature) const {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < size(); ++k) {
    const float* c = &centers[static_cast<std::size_t>(k) * dim];
    double d = 0.0;
    for (int i = 0; i < dim; ++i) d += (static_cast<double>(feature[i]) - c[i]) * (feature[i] - c[i]);
    if (d < best_d) {  // a NaN feature stays with cluster 0
      best_d = d;
      best = k;
    }
  }
  return best;
}

PreferenceOrder PreferenceOrder::parse(const std::string& text, const FeatureClusters& clusters) {
  clusters.validate();
  const int k = clusters.size();
  PreferenceOrder p;
  p.text_ = trim(text);
  p.tier_of_.assign(static_cast<std::size_t>(k), -1);
  if (p.text_.empty()) throw std::invalid_argument("preference order is empty");
  const std::vector<std::string> tiers = split(p.text_, '>');
  for (std::size_t t = 0; t < tiers.size(); ++t) {
    if (trim(tiers[t]).empty())
      throw std::invalid_argument("preference order '" + p.text_ + "': tier " + std::to_string(t + 1) + " is empty");
    for (const std::string& raw : split(tiers[t], '=')) {
      const std::string tok = trim(raw);
      std::vector<int> members;
      if (isId(tok)) {
        const int id = std::stoi(tok);
        if (id >= k)
          throw std::invalid_argument("preference order '" + p.text_ + "': cluster " + tok + " does not exist (the model has " +
                                      std::to_string(k) + ", 0-" + std::to_string(k - 1) + ")");
        members.push_back(id);
      } else {
        if (clusters.names.empty())
          throw std::invalid_argument("preference order '" + p.text_ + "': '" + tok +
                                      "' is not a cluster id, and this model's clusters have no terrain names");
        for (int c = 0; c < k; ++c)
          if (clusters.names[static_cast<std::size_t>(c)] == tok) members.push_back(c);
        if (members.empty()) {  // a terrain this model has no cluster of: noted, not an error
          p.ignored_.push_back(tok);
          continue;
        }
      }
      for (int c : members) {
        if (p.tier_of_[static_cast<std::size_t>(c)] >= 0)
          throw std::invalid_argument("preference order '" + p.text_ + "': cluster " + std::to_string(c) +
                                      (clusters.names.empty() ? "" : " (" + clusters.names[static_cast<std::size_t>(c)] + ")") +
                                      " is ranked twice");
        p.tier_of_[static_cast<std::size_t>(c)] = static_cast<int>(t);
      }
    }
  }
  if (p.ignored_.size() > 0) {
    bool any = false;
    for (int t : p.tier_of_) any = any || t >= 0;
    if (!any) {
      std::ostringstream os;
      os << "preference order '" << p.text_ << "' names no cluster of this model (its clusters' terrains:";
      std::vector<std::string> seen;
      for (const auto& n : clusters.names)
        if (std::find(seen.begin(), seen.end(), n) == seen.end()) seen.push_back(n);
      for (const auto& n : seen) os << " " << n;
      os << ")";
      throw std::invalid_argument(os.str());
    }
  }
  std::string missing;
  for (int c = 0; c < k; ++c)
    if (p.tier_of_[static_cast<std::size_t>(c)] < 0)
      missing += (missing.empty() ? "" : ", ") + std::to_string(c) +
                 (clusters.names.empty() ? "" : " (" + clusters.names[static_cast<std::size_t>(c)] + ")");
  if (!missing.empty())
    throw std::invalid_argument("preference order '" + p.text_ + "' does not rank cluster(s) " + missing);
  // Tiers that only named absent terrains are dropped: the costs spread over the tiers that exist.
  std::vector<int> used(tiers.size(), 0);
  for (int t : p.tier_of_) used[static_cast<std::size_t>(t)] = 1;
  std::vector<int> renumber(tiers.size(), -1);
  int n = 0;
  for (std::size_t t = 0; t < tiers.size(); ++t)
    if (used[t]) renumber[t] = n++;
  for (int& t : p.tier_of_) t = renumber[static_cast<std::size_t>(t)];
  p.tiers_ = n;
  return p;
}

std::vector<float> PreferenceOrder::clusterCosts() const {
  std::vector<float> c(tier_of_.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    c[i] = tiers_ > 1 ? static_cast<float>(tier_of_[i]) / static_cast<float>(tiers_ - 1) : 0.0f;
  return c;
}

std::string PreferenceOrder::canonical() const {
  std::string out;
  for (int t = 0; t < tiers_; ++t) {
    if (t) out += ">";
    bool first = true;
    for (std::size_t c = 0; c < tier_of_.size(); ++c)
      if (tier_of_[c] == t) {
        out += (first ? "" : "=") + std::to_string(c);
        first = false;
      }
  }
  return out;
}

std::vector<float> costsByCluster(const float* features, int n, const FeatureClusters& clusters,
                                  const std::vector<float>& cluster_costs) {
  if (n < 0) throw std::invalid_argument("costsByCluster: n must be >= 0");
  if (static_cast<int>(cluster_costs.size()) != clusters.size())
    throw std::invalid_argument("costsByCluster: " + std::to_string(cluster_costs.size()) + " costs for " +
                                std::to_string(clusters.size()) + " clusters");
  std::vector<float> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const float* f = features + static_cast<std::size_t>(i) * clusters.dim;
    // A non-finite feature has no nearest cluster: NaN (no cost), which markInvalidCostsUnseen
    // turns into an unseen cell, rather than cluster 0's cost.
    bool finite = true;
    for (int d = 0; d < clusters.dim && finite; ++d) finite = std::isfinite(f[d]);
    out[static_cast<std::size_t>(i)] =
        finite ? cluster_costs[static_cast<std::size_t>(clusters.nearest(f))] : std::numeric_limits<float>::quiet_NaN();
  }
  return out;
}

}  // namespace core
}  // namespace sterling
