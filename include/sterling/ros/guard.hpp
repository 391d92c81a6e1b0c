// The callback boundary: an exception thrown out of a nodelet callback kills every nodelet in the
// manager, so each callback body runs inside guarded(), which turns any exception into a throttled
// error naming the nodelet and the topic and returns; the nodelet keeps serving the other streams.
#pragma once

#include <ros/console.h>

#include <chrono>
#include <exception>
#include <map>
#include <mutex>
#include <string>

namespace sterling {
namespace ros_glue {

#define STERLING_STRINGIFY_(x) #x
#define STERLING_STRINGIFY(x) STERLING_STRINGIFY_(x)

/// LOG(...) (NODELET_ERROR, NODELET_WARN, ...) at most once per `throttle`'s period from this call
/// site, for this instance: NODELET_*_THROTTLE's timer is a static of the call site, shared by every
/// instance of the nodelet in the process, so with two cameras' nodelets (or the four costmaps of
/// bev_costmap.test) in one manager a fault of one silenced the same fault of the others for 5 s.
#define STERLING_THROTTLED(throttle, LOG, ...)                                 \
  do {                                                                         \
    if ((throttle).ready(__FILE__ ":" STERLING_STRINGIFY(__LINE__))) LOG(__VA_ARGS__); \
  } while (false)

/// Throttles per key (e.g. topic + fault) instead of per call site: one helper that reports the
/// faults of several topics must not let one topic's errors hide another's.
class KeyedThrottle {
 public:
  explicit KeyedThrottle(double period_s = 5.0) : period_(period_s) {}
  /// True when `key` was not let through within the last period (and records it).
  bool ready(const std::string& key) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = last_.find(key);
    if (it != last_.end() && std::chrono::duration<double>(now - it->second).count() < period_) return false;
    last_[key] = now;
    return true;
  }

 private:
  double period_;
  std::mutex mutex_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_;
};

/// Runs `body`; an exception becomes an error naming `who` and `topic` ("input dropped"), at most
/// once per `throttle`'s period for that pair. The throttle is the instance's own (a nodelet's
/// member): a process-wide one silenced the same fault of another instance on the same topic.
template <class F>
void guarded(KeyedThrottle& throttle, const std::string& who, const std::string& topic, F&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    if (throttle.ready(who + ": " + topic)) ROS_ERROR_STREAM(who << ": " << topic << ": input dropped: " << e.what());
  } catch (...) {
    if (throttle.ready(who + ": " + topic)) ROS_ERROR_STREAM(who << ": " << topic << ": input dropped: unknown exception");
  }
}

}  // namespace ros_glue
}  // namespace sterling
