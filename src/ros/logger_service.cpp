#include "sterling/ros/logger_service.hpp"

#include <log4cxx/logger.h>
#include <log4cxx/logmanager.h>
#include <ros/ros.h>
#include <ros/service_manager.h>
#include <roscpp/GetLoggers.h>

#include <algorithm>
#include <cctype>
#include <mutex>
#include <string>

namespace sterling {
namespace ros_glue {

namespace {

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The loggers and their effective levels, as roscpp's own ~get_loggers reports them ("debug",
// "info", ...), read through log4cxx's LogManager, which keeps ownership of its repository.
bool getLoggers(roscpp::GetLoggers::Request&, roscpp::GetLoggers::Response& res) {
  log4cxx::LoggerList loggers = log4cxx::LogManager::getCurrentLoggers();
  loggers.push_back(log4cxx::Logger::getRootLogger());
  for (const auto& l : loggers) {
    if (!l) continue;
    roscpp::Logger out;
    out.name = l->getName();
    const log4cxx::LevelPtr level = l->getEffectiveLevel();
    out.level = level ? lowercase(level->toString()) : "";
    res.loggers.push_back(out);
  }
  return true;
}

}  // namespace

void installSafeGetLoggers() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Never destroyed: the service lives as long as the process (a static's destructor would run
    // after roscpp's own statics are gone).
    auto* nh = new ros::NodeHandle("~");
    const std::string name = nh->resolveName("get_loggers");
    ros::ServiceManager::instance()->unadvertiseService(name);
    auto* srv = new ros::ServiceServer(nh->advertiseService(name, &getLoggers));
    if (!*srv) ROS_WARN("sterling: could not replace %s (Debian's rosconsole frees its loggers on a call)", name.c_str());
  });
}

}  // namespace ros_glue
}  // namespace sterling
