// The IPT channels: which values of a robot's IMU, joint-state and foot-state messages the
// SpectralWindow sees, and in which order. One definition for the IPT nodelet (src/ros, through the
// message types) and the offline extraction (training/sterling/data/extract.py, through
// sterling._core), so that a model is trained on the spectra it is deployed with.
//   imu:  angular velocity x, y and linear acceleration z
//   legs: positions, then velocities, then efforts of the joints in ~ipt/joints order
//   feet: per foot (kFootNames order) position x, y, z, penetration mean, penetration std
#pragma once

#include <array>
#include <string>
#include <vector>

namespace sterling {
namespace core {

constexpr int kImuChannels = 3;
constexpr int kLegJoints = 12;
constexpr int kLegChannels = 3 * kLegJoints;
constexpr int kFeet = 4;
constexpr int kFootChannels = 5 * kFeet;

/// The feet in channel order (the simulator's names, and what a FootStates message names).
extern const char* const kFootNames[kFeet];

/// Spot's leg joints in channel order: the default of the robot YAML's ipt/joints.
const std::vector<std::string>& defaultLegJoints();

/// Empty when `joints` can be ipt/joints (kLegJoints distinct non-empty names), else the fault.
std::string checkLegJoints(const std::vector<std::string>& joints);

/// Channel count of an IPT stream by name (imu, legs, feet); 0 for an unknown name.
int iptChannels(const std::string& stream);

/// The kImuChannels values of an IMU sample.
std::array<double, kImuChannels> imuChannels(const std::array<double, 3>& angular_velocity,
                                             const std::array<double, 3>& linear_acceleration);

enum class JointPacking {
  kOk,
  kSizeMismatch,  ///< position, velocity or effort has not one entry per name
  kMissingJoint,  ///< some joints of `joints` are in the message, not all
  /// None of `joints` is in the message: another publisher on the topic (an arm, a gripper), not a
  /// fault of the legs stream; the nodelet and `extract` both skip it.
  kOtherPublisher,
};
const char* toString(JointPacking p);

/// 3 * joints.size() values into `channels`: the positions, velocities and efforts of `joints`,
/// looked up by name so that the message's joint order does not matter. The names are checked
/// first (a message of another publisher has none of them, and need not carry velocities), then
/// the sizes. Anything but kOk leaves the reason in `why` and `channels` unusable.
JointPacking packJoints(const std::vector<std::string>& names, const std::vector<double>& position,
                        const std::vector<double>& velocity, const std::vector<double>& effort,
                        const std::vector<std::string>& joints, std::vector<double>& channels, std::string& why);

/// kFootChannels values into `channels`, foot by foot in kFootNames order: by name when the
/// message names its feet (it says which entry is which; a driver's order is its own), else in the
/// message's order. False (and `why`) unless there are kFeet positions, penetration means and
/// penetration stds, and the names are empty or exactly kFootNames in some order.
bool packFeet(const std::vector<std::string>& names, const std::vector<std::array<double, 3>>& position,
              const std::vector<double>& penetration_mean, const std::vector<double>& penetration_std,
              std::vector<double>& channels, std::string& why);

}  // namespace core
}  // namespace sterling
