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

/// A parameter value as T, or std::invalid_argument naming the parameter `name`: a double takes an
/// int or a double; an int takes an int or an integral double in int's range (roscpp's getParam
/// rounded 15.6 to 16 and turned 1e10 into INT_MIN; 25.0 is what a YAML "25.0" gives, and the Python
/// loader reads the same file); a bool takes a bool only; a string a string only.
template <typename T>
T typedValue(const XmlRpc::XmlRpcValue& x, const std::string& name) {
  const auto type = x.getType();
  auto& v = const_cast<XmlRpc::XmlRpcValue&>(x);  // XmlRpcValue's conversions are non-const
  auto refuse = [&](const char* want) -> T {
    std::string got = typeName(x);
    if (type == XmlRpc::XmlRpcValue::TypeDouble) got += " (" + std::to_string(static_cast<double>(v)) + ")";
    throw std::invalid_argument("parameter " + name + " must be " + want + ", got " + got);
  };
  if constexpr (std::is_same_v<T, bool>) {
    return type == XmlRpc::XmlRpcValue::TypeBoolean ? static_cast<bool>(v) : refuse("true or false");
  } else if constexpr (std::is_same_v<T, int>) {
    if (type == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
    if (type == XmlRpc::XmlRpcValue::TypeDouble) {
      const double d = static_cast<double>(v);
      if (std::isfinite(d) && d == std::floor(d) && std::abs(d) <= 2147483647.0) return static_cast<int>(d);
    }
    return refuse("an integer");
  } else if constexpr (std::is_same_v<T, double>) {
    if (type == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
    if (type == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
    return refuse("a number");
  } else {
    static_assert(std::is_same_v<T, std::string>, "typedValue: bool, int, double or std::string");
    return type == XmlRpc::XmlRpcValue::TypeString ? static_cast<std::string>(v) : refuse("a string");
  }
}

/// ~name (private handle) or `def`, of type T; std::invalid_argument for a value of another type.
template <typename T>
T typedParam(const ros::NodeHandle& pnh, const std::string& name, const T& def) {
  XmlRpc::XmlRpcValue x;
  return pnh.getParam(name, x) ? typedValue<T>(x, pnh.resolveName(name)) : def;
}

/// ~name (private handle) or `def`; throws std::invalid_argument when it is set but not a number
/// (NodeHandle::param would return the default for a string "8.0", silently) or is outside [lo, hi].
inline double paramInRange(const ros::NodeHandle& pnh, const std::string& name, double def, double lo, double hi) {
  const double v = typedParam<double>(pnh, name, def);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "parameter " << pnh.resolveName(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
}

/// ~name or `def`, an integer (typedValue<int>) in [lo, hi].
inline int paramInRange(const ros::NodeHandle& pnh, const std::string& name, int def, int lo, int hi) {
  const int v = typedParam<int>(pnh, name, def);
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
  return typedParam<std::string>(pnh, name, def);
}

/// A frame name without tf1's leading '/' (tf2 refuses it on every lookup).
inline std::string withoutLeadingSlash(std::string frame) {
  while (!frame.empty() && frame.front() == '/') frame.erase(frame.begin());
  return frame;
}

/// A tf2 frame name from parameter `key`: tf1's leading '/' is dropped (tf2 refuses it on every
/// lookup); empty means unset; a name with white space is refused.
inline std::string checkedFrame(const ros::NodeHandle& pnh, const std::string& key, const std::string& value) {
  const std::string v = withoutLeadingSlash(value);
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
  return typedParam<bool>(pnh, name, def);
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
  core::visitNavigatorFields(p, [&](const char* field, auto&) { known.insert(field); });
  rejectUnknownKeys(pnh, ns, known);  // and a ~planner that is not a mapping
  core::visitNavigatorFields(p, [&](const char* field, auto& value) {
    value = typedParam<std::decay_t<decltype(value)>>(pnh, ns + "/" + field, value);
  });
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (parameters under " + pnh.resolveName(ns) + ")");
  }
  return p;
}

}  // namespace ros_glue
}  // namespace sterling
