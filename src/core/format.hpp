// Private helper of the core: a message holding up to four numbers (printf conversions of double:
// %g, %.3f, ...), for the reasons the core's checks return.
#pragma once

#include <cstdio>
#include <string>

namespace sterling {
namespace core {
namespace detail {

inline std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

}  // namespace detail
}  // namespace core
}  // namespace sterling
