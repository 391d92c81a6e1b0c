// sterling/ZeroCopyProbe: a diagnostic nodelet. Loaded into the pipeline's manager, it subscribes to
// ~topic (sterling/Bev, from BevNodelet) and reports on ~result how many of the received messages are
// the very objects BevNodelet published (their addresses are in a process-wide record): a serialized
// or copied message never is. Loaded into another process, `same` stays 0. zero_copy.test uses it.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include <map>
#include <mutex>
#include <sstream>

#include "sterling/Bev.h"
#include "sterling/ros/zero_copy.hpp"

namespace sterling {

class ZeroCopyProbe : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string topic;
    pnh.param<std::string>("topic", topic, "bev/bev");
    result_ = pnh.advertise<std_msgs::String>("result", 1, true);
    sub_ = nh.subscribe<sterling::Bev>(topic, 5, [this](const sterling::BevConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++checked_;
      same_ += ros_glue::wasPublished(m.get());
      report();
    });
    self_pub_ = pnh.advertise<sterling::Bev>("self", 1);
    self_sub_ = pnh.subscribe<sterling::Bev>("self", 1, [this](const sterling::BevConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      self_same_ = (m.get() == sent_.get());
      report();
    });
    timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (self_same_ < 0 && self_pub_.getNumSubscribers() > 0) {
        sent_.reset(new sterling::Bev);
        sent_->header.stamp = ros::Time::now();
        self_pub_.publish(sterling::BevConstPtr(sent_));
      }
    });
  }

  void report() {
    std_msgs::String s;
    std::ostringstream os;
    os << "checked=" << checked_ << " same=" << same_ << " self_same=" << self_same_;
    s.data = os.str();
    result_.publish(s);
  }

  std::mutex mutex_;
  ros::Subscriber sub_, self_sub_;
  ros::Publisher result_, self_pub_;
  ros::WallTimer timer_;
  sterling::BevPtr sent_;
  int checked_ = 0, same_ = 0, self_same_ = -1;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::ZeroCopyProbe, nodelet::Nodelet)
