// sterling/IptNodelet: IMU, joint states and foot states -> ipt/features, the same spectral window
// (core::SpectralWindow) and channel selection (packed by sterling/ros/conversions.hpp) as the offline
// extraction (training/sterling/data/extract.py):
//   imu:  angular velocity x, y and linear acceleration z (3)
//   legs: position, velocity, effort of the 12 joints in ~ipt/joints order (36)
//   feet: per foot position x, y, z, penetration mean, std (20)
// Streams are those listed under ~ipt/streams (the robot config); late messages are inserted in
// stamp order, gaps and stale streams are reported per stream in the message (present = false).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>

#include "sterling/FootStates.h"
#include "sterling/IptFeatures.h"
#include "sterling/core/spectral_window.hpp"
#include "sterling/ros/conversions.hpp"
#include "sterling/ros/diagnostics.hpp"
#include "sterling/ros/guard.hpp"
#include "sterling/ros/logger_service.hpp"
#include "sterling/ros/params.hpp"

namespace sterling {

class IptNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros_glue::installSafeGetLoggers();  // Debian's ~get_loggers frees the loggers: see logger_service.hpp
    nh_ = getNodeHandle();
    pnh_ = getPrivateNodeHandle();
    try {
      core::SpectralWindowParams wp;
      ros_glue::rejectUnknownKeys(pnh_, "ipt", {"window", "max_latency", "max_gap_periods", "max_future", "publish_rate",
                                                "streams", "joints"});
      wp.window = ros_glue::paramInRange(pnh_, "ipt/window", wp.window, 0.1, 60.0);
      wp.max_latency = ros_glue::paramInRange(pnh_, "ipt/max_latency", wp.max_latency, 0.0, 10.0);
      wp.max_gap_periods = ros_glue::paramInRange(pnh_, "ipt/max_gap_periods", wp.max_gap_periods, 1.0, 1000.0);
      wp.max_future = ros_glue::paramInRange(pnh_, "ipt/max_future", wp.max_future, 0.0, 10.0);
      rate_ = ros_glue::paramInRange(pnh_, "ipt/publish_rate", 10.0, 0.1, 200.0);
      // The robot YAML's robot/kind, checked as the training tools check it (robot.py): a wheeled
      // robot has an IMU stream only; unset (a YAML of an older version) allows every stream.
      const std::string kind = ros_glue::paramString(pnh_, "robot/kind", "");
      if (!kind.empty() && kind != "legged" && kind != "wheeled")
        throw std::invalid_argument("parameter " + pnh_.resolveName("robot/kind") + " = '" + kind +
                                    "': expected legged or wheeled");
      XmlRpc::XmlRpcValue streams;
      if (!pnh_.getParam("ipt/streams", streams) || streams.getType() != XmlRpc::XmlRpcValue::TypeStruct)
        throw std::invalid_argument("parameter " + pnh_.resolveName("ipt/streams") +
                                    " is missing: load the robot config (config/ROBOT.yaml)");
      std::vector<core::StreamSpec> specs;
      for (const auto& kv : streams) {
        const std::string& name = kv.first;
        const int channels = ros_glue::iptChannels(name);
        if (channels == 0) throw std::invalid_argument("unknown IPT stream '" + name + "' (imu, legs, feet)");
        if (kind == "wheeled" && name != "imu")
          throw std::invalid_argument("IPT stream '" + name + "' on a wheeled robot (" + pnh_.resolveName("robot/kind") +
                                      " wheeled: imu only)");
        const std::string base = "ipt/streams/" + name + "/";
        ros_glue::rejectUnknownKeys(pnh_, "ipt/streams/" + name, {"topic", "rate", "bins"});
        const std::string topic = ros_glue::paramString(pnh_, base + "topic", "");
        if (topic.empty()) throw std::invalid_argument("parameter " + pnh_.resolveName(base + "topic") + " is missing or empty");
        // An invalid graph name would only throw when the first listener connects (connectCb),
        // so it is refused here, at start.
        try {
          nh_.resolveName(topic);
        } catch (const ros::InvalidNameException& e) {
          throw std::invalid_argument("parameter " + pnh_.resolveName(base + "topic") + ": '" + topic +
                                      "' is not a valid topic name: " + e.what());
        }
        const double rate = ros_glue::paramInRange(pnh_, base + "rate", 0.0, 0.5, 10000.0);
        const int bins = ros_glue::paramInRange(pnh_, base + "bins", 0, 0, 100000);
        specs.push_back({name, rate, channels, bins});
        topics_[name] = topic;
      }
      joints_ = core::defaultLegJoints();
      XmlRpc::XmlRpcValue joints;
      if (pnh_.getParam("ipt/joints", joints)) {  // checked here: NodeHandle::param fell back to Spot's for "a b c"
        const std::string name = pnh_.resolveName("ipt/joints");
        if (joints.getType() != XmlRpc::XmlRpcValue::TypeArray)
          throw std::invalid_argument("parameter " + name + " must list " + std::to_string(core::kLegJoints) +
                                      " joint names, got " + ros_glue::typeName(joints));
        joints_.clear();
        for (int k = 0; k < joints.size(); ++k)
          joints_.push_back(ros_glue::typedValue<std::string>(joints[k], name + "[" + std::to_string(k) + "]"));
        const std::string fault = core::checkLegJoints(joints_);
        if (!fault.empty()) throw std::invalid_argument("parameter " + name + ": " + fault);
      }
      window_ = std::make_unique<core::SpectralWindow>(specs, wp);
      diag_ = std::make_unique<ros_glue::NodeletDiagnostics>(
          nh_, pnh_, "sterling ipt (" + getName() + ")", [this](diagnostic_updater::DiagnosticStatusWrapper& s) {
            const int complete = complete_windows_, streams = stream_count_;
            s.add("complete windows in the last published features", std::to_string(complete) + " of " + std::to_string(streams));
            if (streams > 0 && complete < streams)
              s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "IPT windows incomplete (a stream is late or missing)");
          });
    } catch (const std::exception& e) {
      NODELET_FATAL("IptNodelet: %s; the nodelet stays idle", e.what());
      return;
    }
    std::lock_guard<std::mutex> lock(connect_mutex_);
    const ros::SubscriberStatusCallback cb = boost::bind(&IptNodelet::connectCb, this);
    pub_ = nh_.advertise<sterling::IptFeatures>("ipt/features", 5, cb, cb);
    timer_ = nh_.createTimer(ros::Duration(1.0 / rate_), &IptNodelet::tick, this);
  }

  void connectCb() {
    ros_glue::guarded(throttle_, "IptNodelet", "ipt/features (subscribing the IPT streams)", [&] {
      std::lock_guard<std::mutex> lock(connect_mutex_);
      const bool wanted = pub_.getNumSubscribers() > 0;
      if (!wanted && !subs_.empty()) {
        subs_.clear();
      } else if (wanted && subs_.empty()) {
        for (const auto& [name, topic] : topics_) {
          if (name == "imu") subs_.push_back(nh_.subscribe(topic, 400, &IptNodelet::imuCb, this));
          if (name == "legs") subs_.push_back(nh_.subscribe(topic, 50, &IptNodelet::legsCb, this));
          if (name == "feet") subs_.push_back(nh_.subscribe(topic, 50, &IptNodelet::feetCb, this));
        }
      }
    });
  }

  // Returns why the sample was refused (logged here, throttled per fault), or "" when it was kept.
  std::string push(const std::string& stream, const ros::Time& stamp, const std::vector<double>& v) {
    std::lock_guard<std::mutex> lock(window_mutex_);
    const int i = window_->streamIndex(stream);
    const double now = ros::Time::now().toSec();
    const auto r = window_->push(i, stamp.toSec(), v.data(), v.size(), now);
    const std::string& topic = topics_[stream];
    if (window_->lastPushClearedBuffers() && throttle_.ready("time jumped back"))  // a /clock that keeps jumping: no flood
      NODELET_WARN("IptNodelet: %s: the clock (%.3f) is behind buffered samples: time jumped back, buffers cleared",
                   topic.c_str(), now);
    if (r == core::SpectralWindow::PushResult::kRejected) {
      if (throttle_.ready(topic + "rejected"))
        NODELET_ERROR("%s: sample rejected: a value is not finite or beyond +-%g (a driver's 'unknown'?), or it has "
                      "%zu channels", topic.c_str(), core::SpectralWindow::kMaxAbsValue, v.size());
      return "non-finite or implausible values, or wrong channel count";
    }
    if (r == core::SpectralWindow::PushResult::kFuture) {
      if (throttle_.ready(topic + "future"))
        NODELET_ERROR("%s: sample stamped %.3f is %.3f s ahead of the clock %.3f (tolerance %.2f s); refused",
                      topic.c_str(), stamp.toSec(), stamp.toSec() - now, now, window_->params().max_future);
      return "stamped ahead of the clock";
    }
    if (r == core::SpectralWindow::PushResult::kTooOld) {
      if (throttle_.ready(topic + "old")) {
        const auto& p = window_->params();
        NODELET_ERROR("%s: sample stamped %.3f (clock %.3f) is older than the %.2f s kept behind the stream's newest "
                      "sample; dropped", topic.c_str(), stamp.toSec(), now, p.window + p.max_latency + p.history);
      }
      return "older than the window keeps";
    }
    return "";
  }

  void imuCb(const sensor_msgs::ImuConstPtr& m) {
    diag_->serve("IptNodelet", topics_["imu"], [&] { return push("imu", m->header.stamp, ros_glue::packImu(*m)); });
  }

  void legsCb(const sensor_msgs::JointStateConstPtr& m) {
    diag_->serve("IptNodelet", topics_["legs"], [&] { return legs(*m); });
  }

  // One throttled call site per fault, so that one fault's errors cannot hide the other's.
  std::string legs(const sensor_msgs::JointState& msg) {
    std::vector<double> v;
    std::string why;
    switch (ros_glue::packJointStates(msg, joints_, v, why)) {
      case ros_glue::JointPacking::kOk:
        return push("legs", msg.header.stamp, v);
      case ros_glue::JointPacking::kSizeMismatch:
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", topics_["legs"].c_str(), why.c_str());
        return "names and values of different sizes";
      case ros_glue::JointPacking::kMissingJoint:
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", topics_["legs"].c_str(), why.c_str());
        return "a configured joint is missing";
      case ros_glue::JointPacking::kOtherPublisher:
        return "";  // an arm's or a gripper's JointState on the same topic: not the legs', not a fault
    }
    return "unknown joint packing result";
  }

  void feetCb(const sterling::FootStatesConstPtr& msg) {
    diag_->serve("IptNodelet", topics_["feet"], [&] { return feet(*msg); });
  }

  std::string feet(const sterling::FootStates& msg) {
    std::vector<double> v;
    std::string why;
    if (!ros_glue::packFootStates(msg, v, why)) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", topics_["feet"].c_str(), why.c_str());
      return "foot states refused";
    }
    return push("feet", msg.header.stamp, v);
  }

  void tick(const ros::TimerEvent&) {
    ros_glue::guarded(throttle_, "IptNodelet", "ipt/features", [&] { publish(); });
  }

  void publish() {
    if (pub_.getNumSubscribers() == 0) return;
    sterling::IptFeaturesPtr out(new sterling::IptFeatures);
    const ros::Time now = ros::Time::now();
    std::lock_guard<std::mutex> lock(window_mutex_);
    const auto ws = window_->windows(now.toSec());
    for (std::size_t i = 0; i < ws.size(); ++i)  // per stream (windows() is in stream order): each one's fault is said
      if (ws[i].status != core::WindowStatus::kOk && window_throttle_.ready("stream " + std::to_string(i)))
        NODELET_WARN("IptNodelet: %s", ws[i].message.c_str());
    ros_glue::toIptFeatures(*window_, ws, now, *out);
    int complete = 0;
    for (const auto& w : ws) complete += w.status == core::WindowStatus::kOk;
    complete_windows_ = complete;
    stream_count_ = static_cast<int>(ws.size());
    pub_.publish(sterling::IptFeaturesConstPtr(out));
    diag_->published("ipt/features", -1.0);
  }

  ros::NodeHandle nh_, pnh_;
  std::atomic<int> complete_windows_{0}, stream_count_{0};  // of the last features published
  double rate_ = 10.0;
  std::map<std::string, std::string> topics_;
  std::vector<std::string> joints_;
  std::unique_ptr<core::SpectralWindow> window_;
  std::mutex connect_mutex_, window_mutex_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher pub_;
  ros::Timer timer_;
  ros_glue::KeyedThrottle throttle_{5.0};
  ros_glue::KeyedThrottle window_throttle_{10.0};  // incomplete windows: a warning per stream at most every 10 s
  // Last: destroyed first, so its timer callback never reads a member already gone.
  std::unique_ptr<ros_glue::NodeletDiagnostics> diag_;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::IptNodelet, nodelet::Nodelet)
