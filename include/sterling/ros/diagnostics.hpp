// What each nodelet reports on /diagnostics (diagnostic_msgs, through Debian's diagnostic_updater),
// so `rostopic echo /diagnostics` or rqt_runtime_monitor shows a healthy or a sick pipeline: per
// input topic the messages received and rejected and the rate over the last report period, the
// outputs published and their processing latency, and what the nodelet adds (model loaded or not,
// the navigator's status). Counting lives here, once, not in each nodelet.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>

#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "sterling/ros/guard.hpp"

namespace sterling {
namespace ros_glue {

class NodeletDiagnostics {
 public:
  /// What the nodelet adds to its status each period: values (`add`) and, when something is
  /// wrong, a level above OK with its message (`mergeSummary`).
  using Extra = std::function<void(diagnostic_updater::DiagnosticStatusWrapper&)>;

  /// Publishes the status `name` (e.g. "sterling costmap") every `~diagnostic_period` s (the
  /// updater's parameter, default 1 s) of wall time, so a stalled clock still reports.
  NodeletDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, Extra extra = {});
  ~NodeletDiagnostics();
  NodeletDiagnostics(const NodeletDiagnostics&) = delete;
  NodeletDiagnostics& operator=(const NodeletDiagnostics&) = delete;

  /// A message arrived on `topic` (before validation).
  void received(const std::string& topic);
  /// A message of `topic` was refused (`reason`: the fault, as logged); the status turns WARN for
  /// the period in which it happened.
  void rejected(const std::string& topic, const std::string& reason);
  /// One output published, `latency_s` after its input arrived (processing time).
  void published(const std::string& topic, double latency_s);

  /// One input callback: counts the message on `topic`, runs `body` inside guarded() (`who` names
  /// the nodelet in its log) and counts a refusal when `body` returns why it refused the message
  /// ("" when it used it) or throws.
  template <class F>
  void serve(const std::string& who, const std::string& topic, F&& body) {
    received(topic);
    std::string why = "exception (logged)";
    guarded(throttle_, who, topic, [&] { why = std::forward<F>(body)(); });
    if (!why.empty()) rejected(topic, why);
  }

  /// The status as the updater would publish it now (tests, and the timer).
  void fill(diagnostic_updater::DiagnosticStatusWrapper& status);

 private:
  struct Topic {
    long received = 0, rejected = 0, published = 0;
    long received_at_last = 0, rejected_at_last = 0, published_at_last = 0;
    double latency_sum = 0.0, latency_max = 0.0;  ///< s, since the last report
    long latency_n = 0;
    std::string last_reason;
  };
  std::mutex mutex_;
  KeyedThrottle throttle_{5.0};  // this instance's guarded() errors
  std::map<std::string, Topic> topics_;
  ros::WallTime last_report_;
  Extra extra_;
  std::string name_;
  diagnostic_updater::Updater updater_;
  ros::WallTimer timer_;
};

}  // namespace ros_glue
}  // namespace sterling
