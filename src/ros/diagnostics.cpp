#include "sterling/ros/diagnostics.hpp"

#include <diagnostic_msgs/DiagnosticStatus.h>

#include <algorithm>
#include <cstdio>
#include <exception>

#include "sterling/ros/guard.hpp"
#include "sterling/ros/params.hpp"

namespace sterling {
namespace ros_glue {

namespace {
std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// diagnostic_updater reads ~diagnostic_period itself and throws from ros::Duration for 1e10 or NaN
// without naming it: checked first.
ros::NodeHandle& checkedPeriod(ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  paramInRange(pnh, "diagnostic_period", 1.0, 0.01, 3600.0);
  return nh;
}
}  // namespace

NodeletDiagnostics::NodeletDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, Extra extra)
    : last_report_(ros::WallTime::now()), extra_(std::move(extra)), name_(name), updater_(checkedPeriod(nh, pnh), pnh) {
  updater_.setHardwareID("sterling");
  updater_.add(name_, [this](diagnostic_updater::DiagnosticStatusWrapper& s) { fill(s); });
  // The updater publishes at most once per its period; the wall timer only asks it often enough.
  timer_ = nh.createWallTimer(ros::WallDuration(0.25), [this](const ros::WallTimerEvent&) {
    guarded(throttle_, name_, "/diagnostics", [this] { updater_.update(); });
  });
}

NodeletDiagnostics::~NodeletDiagnostics() { timer_.stop(); }

void NodeletDiagnostics::received(const std::string& topic) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++topics_[topic].received;
}

void NodeletDiagnostics::rejected(const std::string& topic, const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  Topic& t = topics_[topic];
  ++t.rejected;
  t.last_reason = reason;
}

void NodeletDiagnostics::published(const std::string& topic, double latency_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  Topic& t = topics_[topic];
  ++t.published;
  if (latency_s >= 0.0) {
    t.latency_sum += latency_s;
    t.latency_max = std::max(t.latency_max, latency_s);
    ++t.latency_n;
  }
}

void NodeletDiagnostics::fill(diagnostic_updater::DiagnosticStatusWrapper& s) {
  s.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    const double dt = std::max(1e-3, (now - last_report_).toSec());
    last_report_ = now;
    std::string rejected_topics;
    for (auto& kv : topics_) {
      Topic& t = kv.second;
      const std::string& k = kv.first;
      if (t.received > 0 || t.rejected > 0) {
        s.add(k + ": received", t.received);
        s.add(k + ": rate (Hz, last period)", fixed((t.received - t.received_at_last) / dt, 1));
        s.add(k + ": rejected", t.rejected);
        if (!t.last_reason.empty()) s.add(k + ": last rejection", t.last_reason);
      }
      if (t.published > 0) {
        s.add(k + ": published", t.published);
        s.add(k + ": rate (Hz, last period)", fixed((t.published - t.published_at_last) / dt, 1));
        if (t.latency_n > 0) {
          s.add(k + ": latency mean (ms, last period)", fixed(1000.0 * t.latency_sum / t.latency_n, 1));
          s.add(k + ": latency max (ms, last period)", fixed(1000.0 * t.latency_max, 1));
        }
      }
      if (t.rejected > t.rejected_at_last)
        rejected_topics += (rejected_topics.empty() ? "" : ", ") + k + " (" + std::to_string(t.rejected - t.rejected_at_last) + ")";
      t.received_at_last = t.received;
      t.rejected_at_last = t.rejected;
      t.published_at_last = t.published;
      t.latency_sum = t.latency_max = 0.0;
      t.latency_n = 0;
    }
    if (!rejected_topics.empty())
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "rejected input in the last period: " + rejected_topics);
  }
  if (extra_) extra_(s);
}

}  // namespace ros_glue
}  // namespace sterling
