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

template <class F>
void guarded(const std::string& who, const std::string& topic, F&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    ROS_ERROR_STREAM_THROTTLE(5.0, who << ": " << topic << ": input dropped: " << e.what());
  } catch (...) {
    ROS_ERROR_STREAM_THROTTLE(5.0, who << ": " << topic << ": input dropped: unknown exception");
  }
}

}  // namespace ros_glue
}  // namespace sterling
