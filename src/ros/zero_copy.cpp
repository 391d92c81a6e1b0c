#include "sterling/ros/zero_copy.hpp"

#include <algorithm>
#include <array>
#include <mutex>

namespace sterling {
namespace ros_glue {
namespace {

std::mutex g_mutex;
std::array<const void*, 64> g_recent{};
std::size_t g_next = 0;

}  // namespace

void rememberPublished(const void* message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_recent[g_next++ % g_recent.size()] = message;
}

bool wasPublished(const void* message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  return std::find(g_recent.begin(), g_recent.end(), message) != g_recent.end();
}

}  // namespace ros_glue
}  // namespace sterling
