// Parameter loading for the nodelets: defaults come from the core structs, values are checked
// against their ranges, and a wrong value fails loudly naming the parameter and the allowed range.
#pragma once

#include <ros/node_handle.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "sterling/core/camera_model.hpp"
#include "sterling/core/navigator.hpp"

namespace sterling {
namespace ros_glue {

/// The XmlRpc type of a parameter value, for error messages.
inline const char* typeName(const XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return "a boolean";
    case XmlRpc::XmlRpcValue::TypeInt: return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble: return "a number";
    case XmlRpc::XmlRpcValue::TypeString: return "a string";
    case XmlRpc::XmlRpcValue::TypeArray: return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct: return "a mapping";
    default: return "another type";
  }
}

/// ~name (private handle) or `def`; throws std::invalid_argument when it is set but not a number
/// (NodeHandle::param would return the default for a string "8.0", silently) or is outside [lo, hi].
inline double paramInRange(const ros::NodeHandle& pnh, const std::string& name, double def, double lo, double hi) {
  double v = def;
  XmlRpc::XmlRpcValue x;
  if (pnh.getParam(name, x)) {
    if (x.getType() == XmlRpc::XmlRpcValue::TypeInt)
      v = static_cast<int>(x);
    else if (x.getType() == XmlRpc::XmlRpcValue::TypeDouble)
      v = static_cast<double>(x);
    else
      throw std::invalid_argument("parameter " + pnh.resolveName(name) + " must be a number, got " + typeName(x));
  }
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "parameter " << pnh.resolveName(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
}

/// ~name or `def`; an integer parameter must be set as one (roscpp would round 15.6 to 16, and turn
/// 1e10 into INT_MIN).
inline int paramInRange(const ros::NodeHandle& pnh, const std::string& name, int def, int lo, int hi) {
  int v = def;
  XmlRpc::XmlRpcValue x;
  if (pnh.getParam(name, x)) {
    if (x.getType() != XmlRpc::XmlRpcValue::TypeInt)
      throw std::invalid_argument("parameter " + pnh.resolveName(name) + " must be an integer, got " + typeName(x));
    v = static_cast<int>(x);
  }
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << "parameter " << pnh.resolveName(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
}

/// ~name or `def`; throws std::invalid_argument when it is set but not a string (a number would
/// otherwise read as the default).
inline std::string paramString(const ros::NodeHandle& pnh, const std::string& name, const std::string& def) {
  XmlRpc::XmlRpcValue x;
  if (!pnh.getParam(name, x)) return def;
  if (x.getType() != XmlRpc::XmlRpcValue::TypeString)
    throw std::invalid_argument("parameter " + pnh.resolveName(name) + " must be a string, got " + typeName(x));
  return static_cast<std::string>(x);
}

/// A tf2 frame name from parameter `key`: tf1's leading '/' is dropped (tf2 refuses it on every
/// lookup); empty means unset; a name with white space is refused.
inline std::string checkedFrame(const ros::NodeHandle& pnh, const std::string& key, std::string v) {
  while (!v.empty() && v.front() == '/') v.erase(v.begin());
  if (v.find_first_of(" \t\n\r") != std::string::npos)
    throw std::invalid_argument("parameter " + pnh.resolveName(key) + " = '" + v + "' is not a frame name (white space)");
  return v;
}

/// A tf frame name: ~name if set, else ~robot/name (the robot YAML's `robot:` section, which the
/// simulator also reads, so one key names the robot's frames for both), else `def`. Empty counts as
/// unset. (The costmap's own frame, `costmap/frame`, is a separate choice: base_link or odom.)
/// Throws std::invalid_argument for a value that is not a string or not a frame name.
inline std::string frameParam(const ros::NodeHandle& pnh, const std::string& name, const std::string& def) {
  for (const std::string& key : {name, "robot/" + name}) {
    const std::string v = checkedFrame(pnh, key, paramString(pnh, key, ""));
    if (!v.empty()) return v;
  }
  return def;
}

/// Refuses keys under ~ns that are not in `known` (a misspelt key is a default silently kept), and
/// an ~ns that is not a mapping.
inline void rejectUnknownKeys(const ros::NodeHandle& pnh, const std::string& ns, const std::set<std::string>& known) {
  XmlRpc::XmlRpcValue all;
  if (!pnh.getParam(ns, all)) return;
  if (all.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    throw std::invalid_argument("parameter " + pnh.resolveName(ns) + " must be a mapping, got " + typeName(all));
  for (const auto& kv : all)
    if (!known.count(kv.first)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("unknown parameter " + pnh.resolveName(ns + "/" + kv.first) + " (known: " + list + ")");
    }
}

/// ~name (private handle) or `def`; throws std::invalid_argument when it is set but not a boolean
/// (a "false" string would otherwise read as the default).
inline bool paramBool(const ros::NodeHandle& pnh, const std::string& name, bool def) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return def;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
    throw std::invalid_argument("parameter " + pnh.resolveName(name) + " must be true or false");
  return static_cast<bool>(v);
}

/// The BEV's ground region from ~bev/{resolution, x_min, x_max, half_width} (core defaults).
inline core::BevSpec loadBevSpec(const ros::NodeHandle& pnh) {
  const core::BevSpec d;
  core::BevSpec s;
  rejectUnknownKeys(pnh, "bev", {"resolution", "x_min", "x_max", "half_width"});
  s.resolution = paramInRange(pnh, "bev/resolution", d.resolution, 1.0, 1000.0);
  s.x_min = paramInRange(pnh, "bev/x_min", d.x_min, -50.0, 50.0);
  s.x_max = paramInRange(pnh, "bev/x_max", d.x_max, -50.0, 100.0);
  s.half_width = paramInRange(pnh, "bev/half_width", d.half_width, 0.05, 50.0);
  s.validate();
  return s;
}

/// Every field of core::NavigatorParams (planner fields included) from ~<ns>/<field>, defaults from
/// the core struct, one list for all (core::visitNavigatorFields). A value of the wrong type, an
/// unknown key under ~<ns> and an out-of-range value throw std::invalid_argument naming the
/// parameter: a misspelt or mistyped key is never silently ignored.
inline core::NavigatorParams loadNavigatorParams(const ros::NodeHandle& pnh, const std::string& ns = "planner") {
  core::NavigatorParams p;
  std::set<std::string> known;
  auto read = [&](const char* field, auto& value) {
    using T = std::decay_t<decltype(value)>;
    const std::string key = ns + "/" + field;
    known.insert(field);
    XmlRpc::XmlRpcValue v;
    if (!pnh.getParam(key, v)) return;
    const auto type = v.getType();
    const std::string name = pnh.resolveName(key);
    if constexpr (std::is_same_v<T, bool>) {
      if (type != XmlRpc::XmlRpcValue::TypeBoolean) throw std::invalid_argument("parameter " + name + " must be true or false");
      value = static_cast<bool>(v);
    } else if constexpr (std::is_same_v<T, int>) {
      if (type != XmlRpc::XmlRpcValue::TypeInt) throw std::invalid_argument("parameter " + name + " must be an integer");
      value = static_cast<int>(v);
    } else {
      if (type == XmlRpc::XmlRpcValue::TypeInt)
        value = static_cast<int>(v);
      else if (type == XmlRpc::XmlRpcValue::TypeDouble)
        value = static_cast<double>(v);
      else
        throw std::invalid_argument("parameter " + name + " must be a number");
    }
  };
  XmlRpc::XmlRpcValue all;
  if (pnh.getParam(ns, all) && all.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    throw std::invalid_argument("parameter " + pnh.resolveName(ns) + " must be a mapping, got " + typeName(all));
  core::visitNavigatorFields(p, read);
  if (pnh.getParam(ns, all))
    for (const auto& kv : all)
      if (!known.count(kv.first))
        throw std::invalid_argument("unknown parameter " + pnh.resolveName(ns + "/" + kv.first) +
                                    " (see the README's planner parameters)");
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (parameters under " + pnh.resolveName(ns) + ")");
  }
  return p;
}

}  // namespace ros_glue
}  // namespace sterling
