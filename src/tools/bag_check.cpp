// bag_check: reads a rosbag with the C++ rosbag API and prints, per topic, the message type, the
// count, the first and last header stamps, whether the stamps never go backwards, and the frame ids.
// Used by the tests (bags written by the Python simulator must read back in C++) and by users to
// check a recorded bag before training. Exit code 1 if the bag cannot be read.
//
//   rosrun sterling bag_check FILE.bag
//   topic <name> type <type> count <n> first <s> last <s> monotonic <0|1> frames <a,b>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "sterling/FootStates.h"
#include "sterling/TerrainLabel.h"
#include "sterling/TerrainMap.h"

namespace {

struct TopicStats {
  std::string type;
  std::size_t count = 0;
  double first = -1.0, last = -1.0;
  bool monotonic = true;
  std::set<std::string> frames;
};

template <class M>
std::optional<std_msgs::Header> headerAs(const rosbag::MessageInstance& m) {
  auto p = m.instantiate<M>();
  if (!p) return std::nullopt;
  return p->header;
}

std::optional<std_msgs::Header> header(const rosbag::MessageInstance& m) {
  const std::string& t = m.getDataType();
  if (t == "sensor_msgs/Imu") return headerAs<sensor_msgs::Imu>(m);
  if (t == "sensor_msgs/JointState") return headerAs<sensor_msgs::JointState>(m);
  if (t == "sensor_msgs/CompressedImage") return headerAs<sensor_msgs::CompressedImage>(m);
  if (t == "sensor_msgs/Image") return headerAs<sensor_msgs::Image>(m);
  if (t == "sensor_msgs/CameraInfo") return headerAs<sensor_msgs::CameraInfo>(m);
  if (t == "sensor_msgs/LaserScan") return headerAs<sensor_msgs::LaserScan>(m);
  if (t == "nav_msgs/Odometry") return headerAs<nav_msgs::Odometry>(m);
  if (t == "geometry_msgs/PoseStamped") return headerAs<geometry_msgs::PoseStamped>(m);
  if (t == "sterling/FootStates") return headerAs<sterling::FootStates>(m);
  if (t == "sterling/TerrainLabel") return headerAs<sterling::TerrainLabel>(m);
  if (t == "sterling/TerrainMap") return headerAs<sterling::TerrainMap>(m);
  if (t == "tf2_msgs/TFMessage") {
    auto p = m.instantiate<tf2_msgs::TFMessage>();
    if (p && !p->transforms.empty()) {
      std_msgs::Header h = p->transforms.front().header;
      h.frame_id += ">" + p->transforms.front().child_frame_id;
      return h;
    }
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: bag_check FILE.bag\n";
    return 2;
  }
  std::map<std::string, TopicStats> stats;
  try {
    // Constructed first, then opened: when open() throws on a damaged bag, ~Bag still runs and frees
    // what it had read (the opening constructor leaks its connection records then; found by fuzzing).
    rosbag::Bag bag;
    bag.open(argv[1], rosbag::bagmode::Read);
    rosbag::View view(bag);
    for (const rosbag::MessageInstance& m : view) {
      TopicStats& s = stats[m.getTopic()];
      s.type = m.getDataType();
      ++s.count;
      const auto h = header(m);
      const double t = h ? h->stamp.toSec() : m.getTime().toSec();
      if (s.first < 0) s.first = t;
      if (t < s.last) s.monotonic = false;
      s.last = t;
      if (h) s.frames.insert(h->frame_id);
    }
  } catch (const std::exception& e) {
    std::cerr << argv[1] << ": cannot read the bag: " << e.what() << "\n";
    return 1;
  }
  for (const auto& [topic, s] : stats) {
    std::string frames;
    for (const auto& f : s.frames) frames += (frames.empty() ? "" : ",") + (f.empty() ? std::string("-") : f);
    std::printf("topic %s type %s count %zu first %.9f last %.9f monotonic %d frames %s\n", topic.c_str(),
                s.type.c_str(), s.count, s.first, s.last, s.monotonic ? 1 : 0, frames.empty() ? "-" : frames.c_str());
  }
  return 0;
}
