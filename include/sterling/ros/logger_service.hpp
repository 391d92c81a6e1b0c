// A ~get_loggers service that does not free the logging system.
#pragma once

namespace sterling {
namespace ros_glue {

/// Replaces this process's ~get_loggers service (once per process; every nodelet calls it in onInit).
///
/// Why: Debian 12's rosconsole (1.14.3-10, patched for log4cxx 1.0) wraps log4cxx's raw logger
/// repository pointer in a new owning shared_ptr inside ros::console::get_loggers, so one call of
/// ~get_loggers (rqt_logger_level, `rosconsole list`) deletes the repository, and the next logger
/// service call (set_logger_level, get_loggers) segfaults the whole manager. Measured: a bare
/// `nodelet manager` dies at the second call (valgrind: invalid read in LogManager::getLoggerLS of
/// memory freed by Hierarchy::~Hierarchy from ros::console::impl::get_loggers). The replacement lists
/// log4cxx's loggers without taking ownership of anything.
void installSafeGetLoggers();

}  // namespace ros_glue
}  // namespace sterling
