#include "sterling/core/ipt_channels.hpp"

#include <algorithm>
#include <cstddef>

namespace sterling {
namespace core {

const char* const kFootNames[kFeet] = {"front_left", "front_right", "rear_left", "rear_right"};

const std::vector<std::string>& defaultLegJoints() {
  static const std::vector<std::string> joints = {"fl_hip_x", "fl_hip_y", "fl_knee", "fr_hip_x", "fr_hip_y", "fr_knee",
                                                  "hl_hip_x", "hl_hip_y", "hl_knee", "hr_hip_x", "hr_hip_y", "hr_knee"};
  return joints;
}

std::string checkLegJoints(const std::vector<std::string>& joints) {
  if (joints.size() != static_cast<std::size_t>(kLegJoints))
    return "expected " + std::to_string(kLegJoints) + " distinct joint names, got " + std::to_string(joints.size());
  for (std::size_t k = 0; k < joints.size(); ++k) {
    if (joints[k].empty()) return "joint " + std::to_string(k) + " is an empty name";
    if (std::find(joints.begin(), joints.begin() + static_cast<std::ptrdiff_t>(k), joints[k]) !=
        joints.begin() + static_cast<std::ptrdiff_t>(k))
      return "joint '" + joints[k] + "' is named twice";
  }
  return "";
}

int iptChannels(const std::string& stream) {
  return stream == "imu" ? kImuChannels : stream == "legs" ? kLegChannels : stream == "feet" ? kFootChannels : 0;
}

std::array<double, kImuChannels> imuChannels(const std::array<double, 3>& angular_velocity,
                                             const std::array<double, 3>& linear_acceleration) {
  return {angular_velocity[0], angular_velocity[1], linear_acceleration[2]};
}

const char* toString(JointPacking p) {
  switch (p) {
    case JointPacking::kOk: return "ok";
    case JointPacking::kSizeMismatch: return "size_mismatch";
    case JointPacking::kMissingJoint: return "missing_joint";
    case JointPacking::kOtherPublisher: return "other_publisher";
  }
  return "unknown";
}

namespace {

// "'a', 'b', 'c', ... (7 names)": what a message names, shortened for a log line.
std::string shownNames(const std::vector<std::string>& names) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(names.size(), 4);
  for (std::size_t k = 0; k < shown; ++k) s += (k ? ", '" : "'") + names[k] + "'";
  if (names.size() > shown) s += ", ...";
  return s + " (" + std::to_string(names.size()) + " names)";
}

}  // namespace

JointPacking packJoints(const std::vector<std::string>& names, const std::vector<double>& position,
                        const std::vector<double>& velocity, const std::vector<double>& effort,
                        const std::vector<std::string>& joints, std::vector<double>& channels, std::string& why) {
  const std::size_t n = names.size(), m = joints.size();
  std::vector<std::size_t> index(m);
  std::vector<const std::string*> missing;
  for (std::size_t j = 0; j < m; ++j) {
    const auto it = std::find(names.begin(), names.end(), joints[j]);
    if (it == names.end())
      missing.push_back(&joints[j]);
    else
      index[j] = static_cast<std::size_t>(it - names.begin());
  }
  if (m > 0 && missing.size() == m) {
    why = "none of the configured joints (ipt/joints, the first '" + joints[0] + "') in a message naming " +
          (n ? shownNames(names) : std::string("no joint")) + ": another publisher";
    return JointPacking::kOtherPublisher;
  }
  if (!missing.empty()) {
    why = "joint '" + *missing[0] + "' is missing (" + std::to_string(missing.size()) + " of " + std::to_string(m) +
          " configured joints; the message names " + shownNames(names) + ")";
    return JointPacking::kMissingJoint;
  }
  if (position.size() != n || velocity.size() != n || effort.size() != n) {
    why = std::to_string(n) + " names but " + std::to_string(position.size()) + " positions, " +
          std::to_string(velocity.size()) + " velocities and " + std::to_string(effort.size()) +
          " efforts (the legs stream needs all three of every joint)";
    return JointPacking::kSizeMismatch;
  }
  channels.assign(3 * m, 0.0);
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t k = index[j];
    channels[j] = position[k];
    channels[m + j] = velocity[k];
    channels[2 * m + j] = effort[k];
  }
  return JointPacking::kOk;
}

bool packFeet(const std::vector<std::string>& names, const std::vector<std::array<double, 3>>& position,
              const std::vector<double>& penetration_mean, const std::vector<double>& penetration_std,
              std::vector<double>& channels, std::string& why) {
  const std::size_t feet = static_cast<std::size_t>(kFeet);
  if (position.size() != feet || penetration_mean.size() != feet || penetration_std.size() != feet) {
    why = "expected " + std::to_string(kFeet) + " feet, got " + std::to_string(position.size()) + " positions, " +
          std::to_string(penetration_mean.size()) + " penetration means and " + std::to_string(penetration_std.size()) +
          " penetration stds";
    return false;
  }
  std::size_t order[kFeet] = {0, 1, 2, 3};
  if (!names.empty()) {
    bool ok = names.size() == feet;
    for (std::size_t f = 0; ok && f < feet; ++f) {
      const auto it = std::find(names.begin(), names.end(), kFootNames[f]);
      ok = it != names.end() && std::count(names.begin(), names.end(), kFootNames[f]) == 1;
      if (ok) order[f] = static_cast<std::size_t>(it - names.begin());
    }
    if (!ok) {
      why = "feet named";
      for (std::size_t k = 0; k < names.size(); ++k) why += (k ? ", " : " ") + names[k];
      why += "; expected front_left, front_right, rear_left, rear_right";
      return false;
    }
  }
  channels.clear();
  channels.reserve(static_cast<std::size_t>(kFootChannels));
  for (std::size_t f = 0; f < feet; ++f) {
    const std::size_t k = order[f];
    channels.insert(channels.end(),
                    {position[k][0], position[k][1], position[k][2], penetration_mean[k], penetration_std[k]});
  }
  return true;
}

}  // namespace core
}  // namespace sterling
